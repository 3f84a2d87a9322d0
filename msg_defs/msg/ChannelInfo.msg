# One accelerometer channel of an AccelerationBlock: where it sits and what it measures.

# Mounting location on the track (the "location" field).
uint8 LOCATION_UNKNOWN=0
uint8 LOCATION_RAIL_HEAD=1
uint8 LOCATION_RAIL_FOOT=2
uint8 LOCATION_RAIL_WEB=3
uint8 LOCATION_SLEEPER=4
uint8 LOCATION_SLAB=5
uint8 LOCATION_LADDER_BEAM=6
uint8 LOCATION_RAIL_DAMPER=7
uint8 LOCATION_GROUND=8

# Measuring axis in the track frame (the "axis" field).
uint8 AXIS_UNKNOWN=0
uint8 AXIS_VERTICAL=1
uint8 AXIS_LATERAL=2
uint8 AXIS_LONGITUDINAL=3

# Unique channel name within the station, e.g. "rail_left_mid".
string id
uint8 location
uint8 axis
# Chainage of the sensor along the track, m (0 when unknown).
float64 position_m
# Distance from the nearest rail support along the track, m: 0 above a support,
# spacing/2 at mid-span; NaN when unknown.
float64 offset_from_support_m
# Measuring range of the sensor chain, m/s^2 (peak). Samples at or beyond it are
# treated as clipped. 0 = unknown (no clipping check).
float32 full_scale_m_s2
