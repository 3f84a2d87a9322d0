# A block of synchronised multi-channel acceleration samples from one
# data-acquisition unit. Sized for 1-64 channels at up to 51.2 kHz: send blocks of
# 0.05-0.2 s (rclpy delivers a few thousand messages/s, whatever their size).

# header.stamp: time of the FIRST sample of every channel (the DAQ clock, or
# /clock in simulation). header.frame_id: the station's frame.
std_msgs/Header header
# Station (measurement site) identifier, e.g. "km12_350_up".
string station_id
# Increments by exactly 1 per block from this station; a jump is a gap, a repeat
# or a step back is a duplicate or a restart.
uint64 sequence
# Sampling rate of every channel, Hz (> 0).
float64 sample_rate_hz
# Number of samples in each channel; len(samples_m_s2) = len(channels) * this.
uint32 samples_per_channel
# One entry per channel, in the order of the sample data.
ChannelInfo[] channels
# Acceleration, m/s^2, channel-major:
# samples_m_s2[c * samples_per_channel + k] is sample k of channel c.
float32[] samples_m_s2
