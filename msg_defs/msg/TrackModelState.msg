# State of the track twin: its parameters (as fitted online) and resonance table.

# header.stamp: time of the last update.
std_msgs/Header header
string station_id
# Preset name or YAML file the model was built from.
string model_source
# Parallel arrays: parameter name (dotted, units in the name, e.g.
# "support.pad_stiffness_n_m"), value, standard deviation (NaN when not fitted),
# and unit.
string[] parameter_names
float64[] parameter_values
float64[] parameter_std
string[] parameter_units
Resonance[] resonances
# Floquet bounding frequencies of the periodic track (pass/stop band edges), Hz.
float64[] bounding_frequencies_hz
# Quality of the last fit, 0-1 (coefficient of determination; NaN before the first fit).
float32 fit_quality
uint32 passes_fitted
# The pass and rail->support pair of the latest fit (0 and empty before the first fit).
uint64 last_fit_pass_id
string last_fit_pair
