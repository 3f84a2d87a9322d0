# Summary of one train passing the station.
uint8 SPEED_SOURCE_UNKNOWN=0
uint8 SPEED_SOURCE_AXLE_SPACING=1   # the axle pattern of the pass matched to the vehicle table
uint8 SPEED_SOURCE_TOPIC=2          # from a speed topic (odometry, signalling)
uint8 SPEED_SOURCE_PARAMETER=3      # a configured fixed speed
uint8 SPEED_SOURCE_TIME_OF_FLIGHT=4 # lag between two rail sensors metres apart
uint8 SPEED_SOURCE_SIGNALS=5        # axle pattern and time of flight, agreeing
# header.stamp: time the pass-by was detected as ended.
std_msgs/Header header
string station_id
# Increments by 1 per detected pass at this station.
uint64 pass_id
builtin_interfaces/Time start
builtin_interfaces/Time end
# Times of the axles over the sensor (the matched axle pattern; else the envelope's peaks).
builtin_interfaces/Time[] axle_times
# Train speed, m/s, and its standard uncertainty, m/s (NaN when unknown).
float64 speed_m_s
float64 speed_std_m_s
uint8 speed_source
# How the speed was found, or why it is unknown (never empty).
string speed_reason
# The vehicle of the table whose axle pattern matched (empty: none).
string vehicle
# Wheelbase of the matched vehicle's first bogie, m (NaN when no pattern matched).
float64 bogie_wheelbase_m
# Channel the detection ran on.
string channel_id
