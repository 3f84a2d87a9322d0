# A named resonance of the track model.

# e.g. "rail_on_pad", "pinned_pinned", "sleeper_on_foundation", "p2".
string name
float64 frequency_hz
# One line on what it is.
string meaning
