# One spectral peak of a pass-by spectrum and what it means on the rail.

# Peak frequency (sub-bin interpolated), Hz, and its -3 dB width, Hz.
float64 frequency_hz
float64 width_hz
# Peak level, dB re 1e-6 m/s^2 (band power around the peak), and its height over the
# local noise floor, dB.
float32 level_db
float32 snr_db
# Wavelength on the rail lambda = v / f, m (NaN without a speed).
float64 wavelength_m
# Wheel polygon order n = pi D f / v for a wheel of diameter D (NaN when not applicable).
float64 polygon_order
# Nearest model resonance (empty when none lies within the tolerance) and its frequency, Hz.
string nearest_resonance
float64 nearest_resonance_hz
