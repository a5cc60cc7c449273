# "Ready for episode N": sent by the human node after it has reset for an EpisodeStart.
std_msgs/Header header     # stamp: the EpisodeStart's stamp
uint64 episode             # EpisodeStart.episode acknowledged
string node                # fully-qualified name of the node that is ready
