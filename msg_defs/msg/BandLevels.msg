# Fractional-octave band levels of one channel (IEC 61260-1:2014, base-10 system).

uint8 METHOD_PSD_INTEGRATION=0   # integration of a Welch PSD over each band (partial bins weighted)
uint8 METHOD_FILTER_BANK=1       # time-domain Butterworth filter bank (IEC 61260-1 graded)

# header.stamp: time of the last sample included.
std_msgs/Header header
string station_id
string channel_id
# Bands per octave: 1 (octave) or 3 (one-third octave).
uint8 bands_per_octave
uint8 method
# Exact mid-band frequencies, Hz (f_m = 1000 * 10^(3x/(10 b)) base-10); nominal labels are for display only.
float64[] mid_frequencies_hz
# Band levels, dB re reference_value (NaN where the band could not be resolved).
float32[] levels_db
# Reference of the levels, in reference_unit: 1e-6 m/s^2 (ISO 1683) for acceleration.
float64 reference_value
string reference_unit
# Frequency weighting applied: "Z" (none), "Wk" (ISO 2631-1), ...
string weighting
# Averaging time of the levels, s.
float64 integration_time_s
# Overall (all-band) level, dB re reference_value.
float32 overall_level_db
