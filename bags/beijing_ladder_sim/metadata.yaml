rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 13100000000
  files:
  - duration:
      nanoseconds: 13100000000
    message_count: 134
    path: beijing_ladder_sim.mcap
    starting_time:
      nanoseconds_since_epoch: 1765000000000000000
  message_count: 134
  relative_file_paths:
  - beijing_ladder_sim.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1765000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 132
    topic_metadata:
      name: /trackvib/beijing/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: trackvib_msgs/msg/AccelerationBlock
      type_description_hash: 
        RIHS01_63cc91ca77151d8b0b0b21dc998095d81946aa3d706945ac3e884c8d2a183ee3
  - message_count: 2
    topic_metadata:
      name: /trackvib/beijing/speed
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  version: 9
