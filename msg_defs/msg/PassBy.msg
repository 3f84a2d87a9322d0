# Summary of one train passing the station.

uint8 SPEED_SOURCE_UNKNOWN=0
uint8 SPEED_SOURCE_AXLE_SPACING=1   # v = bogie wheelbase / time between the bogie's axle impacts
uint8 SPEED_SOURCE_TOPIC=2          # from a speed topic (odometry, signalling)
uint8 SPEED_SOURCE_PARAMETER=3      # a configured fixed speed

# header.stamp: time the pass-by was detected as ended.
std_msgs/Header header
string station_id
# Increments by 1 per detected pass at this station.
uint64 pass_id
builtin_interfaces/Time start
builtin_interfaces/Time end
# Times of the detected axle impacts on the sensor.
builtin_interfaces/Time[] axle_times
# Train speed, m/s, and its standard deviation, m/s (NaN when unknown).
float64 speed_m_s
float64 speed_std_m_s
uint8 speed_source
# Bogie wheelbase used for the axle-spacing speed, m (NaN when not used).
float64 bogie_wheelbase_m
# Channel the detection ran on.
string channel_id
