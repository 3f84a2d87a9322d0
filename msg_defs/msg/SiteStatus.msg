# One station's state as kept by the network aggregator (trackvib network). SI units.

string station_id
# Stamp of the newest message received from the station (its clock).
builtin_interfaces/Time last_seen
# Passes seen since the aggregator started, and the newest one.
uint32 passes
uint32 last_pass_id
builtin_interfaces/Time last_pass_end
float64 last_pass_speed_m_s
# Newest corrugation risk (the highest over the station's channels in its newest pass), 0-1,
# and its least-squares slope over the last trend_passes passes, 1/day (NaN with < 3 passes).
float32 corrugation_risk
float32 corrugation_risk_trend_per_day
# Newest fitted pad stiffness, N/m (NaN before a fit), and its slope, (N/m)/day.
float64 pad_stiffness_n_m
float64 pad_stiffness_trend_n_m_per_day
# Highest severity among the station's raised alerts (Alert SEVERITY_* values), for sensor
# faults and for all kinds; the raised alerts as "kind/source/condition".
uint8 sensor_health
uint8 worst_severity
string[] active_alerts
