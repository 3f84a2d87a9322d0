rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 49900000000
  files:
  - duration:
      nanoseconds: 49900000000
    message_count: 500
    path: metro_tangent_corrugation.mcap
    starting_time:
      nanoseconds_since_epoch: 1765000000000000000
  message_count: 500
  relative_file_paths:
  - metro_tangent_corrugation.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1765000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 500
    topic_metadata:
      name: /trackvib/demo_station/accel
      offered_qos_profiles: []
      serialization_format: cdr
      type: trackvib_msgs/msg/AccelerationBlock
      type_description_hash: 
        RIHS01_63cc91ca77151d8b0b0b21dc998095d81946aa3d706945ac3e884c8d2a183ee3
  version: 9
