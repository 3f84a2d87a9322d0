# An alert raised by the trackvib analytics. Every alert names what triggered it.

uint8 SEVERITY_OK=0        # the condition has cleared (sent once after an alert)
uint8 SEVERITY_INFO=1
uint8 SEVERITY_WARNING=2
uint8 SEVERITY_ALARM=3

# Kinds (the "kind" field).
string KIND_RESONANCE=resonance
string KIND_CORRUGATION_RISK=corrugation_risk
string KIND_PAD_DRIFT=pad_drift
string KIND_SENSOR_FAULT=sensor_fault

# header.stamp: time (message clock) of the data that raised the alert.
std_msgs/Header header
string station_id
string kind
uint8 severity
# Channel or node the alert is about.
string source
# The condition within kind and source, e.g. the fault ("flat_line", "sequence_gap"), "risk",
# "passing_frequency", "pad_stiffness": alerts of one (kind, source, condition) raise and clear together.
string condition
# Pass-by it belongs to (0 when none).
uint64 pass_id
# The triggering quantities; NaN where not applicable.
float64 frequency_hz
float64 wavelength_m
float64 speed_m_s
float64 value
float64 threshold
string unit
# Model resonance and band involved (empty when none), e.g. "pinned_pinned", "1/3-oct 1000 Hz".
string resonance
string band
# One sentence: why the alert was raised.
string reason
