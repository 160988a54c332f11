// Prints twist's hand-defined ROS message types (estimator/io/rosbag/event_msgs.h) as
// "TYPE\nMD5\nLENGTH\nDEFINITION" blocks, for msgdefs.py to check against genmsg.
#include <iostream>

#include "event_msgs.h"

namespace {
template <class M>
void print() {
  namespace mt = ros::message_traits;
  const std::string def = mt::Definition<M>::value();
  std::cout << mt::DataType<M>::value() << "\n" << mt::MD5Sum<M>::value() << "\n" << def.size() << "\n" << def;
}
}  // namespace

int main() {
  using namespace twist::io::rosmsg;
  print<dvs_msgs::Event>();
  print<dvs_msgs::EventArray>();
  print<prophesee_event_msgs::Event>();
  print<prophesee_event_msgs::EventArray>();
  return 0;
}
