# The network aggregator's table of stations (trackvib network), published periodically.

# header.stamp: the aggregator's clock at publication.
std_msgs/Header header
SiteStatus[] sites
# Stations whose worst raised alert is a warning / an alarm.
uint32 sites_with_warning
uint32 sites_with_alarm
