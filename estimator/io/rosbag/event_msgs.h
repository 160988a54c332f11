// The event-camera message types of ROS 1 that Debian does not package, defined by hand as
// roscpp's generated headers would define them: dvs_msgs/Event and dvs_msgs/EventArray
// (uzh-rpg/rpg_dvs_ros, what ESIM, the Event Camera Dataset and MVSEC record) and
// prophesee_event_msgs/Event and EventArray (prophesee_ros_wrapper, read only).
//
// A bag stores each connection's type name, MD5 sum and full definition; ROS tools (rosbag,
// rqt_bag, genpy's dynamic classes) trust them, and MessageInstance::instantiate<T>() refuses a
// message whose MD5 differs from T's. So the MD5 sums and definitions below must be genmsg's for
// the upstream .msg files (comments included in the definition: genmsg keeps them). The test
// rosbag_msgdefs recomputes both with Debian's python3-genmsg from the .msg texts quoted here.
//
//   dvs_msgs/Event.msg:       uint16 x, uint16 y, time ts, bool polarity
//   dvs_msgs/EventArray.msg:  Header header, uint32 height, uint32 width, Event[] events
//   prophesee_event_msgs: the same fields, so the same MD5 sums (the wire formats are equal).
//
// Private to the bag library: it includes roscpp's headers, which twist's public headers never do.
#pragma once

#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <ros/time.h>
#include <std_msgs/Header.h>

#include <cstdint>
#include <string>
#include <vector>

namespace twist::io::rosmsg {

// The field layout both packages share; Tag tells the two packages' types apart.
template <class Tag>
struct EventT {
  std::uint16_t x = 0;
  std::uint16_t y = 0;
  ros::Time ts;
  std::uint8_t polarity = 0;  // bool on the wire (1 byte): 1 ON (brighter), 0 OFF
};

template <class Tag>
struct EventArrayT {
  std_msgs::Header header;
  std::uint32_t height = 0;
  std::uint32_t width = 0;
  std::vector<EventT<Tag>> events;
};

struct DvsTag {
  static constexpr const char* package = "dvs_msgs";
  // dvs_msgs/msg/Event.msg and EventArray.msg of rpg_dvs_ros, verbatim.
  static constexpr const char* event_msg = "# A DVS event\nuint16 x\nuint16 y\ntime ts\nbool polarity\n";
  static constexpr const char* array_msg =
      "# This message contains an array of events\n"
      "# (0, 0) is at top-left corner of image\n"
      "#\n"
      "\n"
      "Header header\n"
      "\n"
      "uint32 height         # image height, that is, number of rows\n"
      "uint32 width          # image width, that is, number of columns\n"
      "\n"
      "# an array of events\n"
      "Event[] events\n";
};

struct PropheseeTag {
  static constexpr const char* package = "prophesee_event_msgs";
  // prophesee_event_msgs/msg/Event.msg of prophesee_ros_wrapper, verbatim. Its EventArray.msg
  // has the fields below; its comments were not at hand, and twist only reads this type (the
  // definition text is then never used: instantiate() checks the MD5, which ignores comments).
  static constexpr const char* event_msg = "# A single event message\nuint16 x\nuint16 y\ntime ts\nbool polarity\n";
  static constexpr const char* array_msg = "Header header\nuint32 height\nuint32 width\nEvent[] events\n";
};

namespace dvs_msgs {
using Event = EventT<DvsTag>;
using EventArray = EventArrayT<DvsTag>;
}  // namespace dvs_msgs
namespace prophesee_event_msgs {
using Event = EventT<PropheseeTag>;
using EventArray = EventArrayT<PropheseeTag>;
}  // namespace prophesee_event_msgs

// genmsg's MD5 of Event: md5("uint16 x\nuint16 y\ntime ts\nbool polarity"); of EventArray:
// md5("<Header's md5> header\nuint32 height\nuint32 width\n<Event's md5> events").
constexpr const char* kEventMd5 = "40d339b261445b8ce9a6fef01267cd5d";
constexpr const char* kEventArrayMd5 = "5e8beee5a6c107e504c2e78903c224b8";

// genmsg's full text: the message's own text, then each dependency after a line of 80 '='
// and "MSG: <type>", in the order genmsg lists them (Header first, then Event).
template <class Tag>
const std::string& event_array_definition() {
  static const std::string text = std::string(Tag::array_msg) + "\n" + std::string(80, '=') +
                                  "\nMSG: std_msgs/Header\n" +
                                  ros::message_traits::Definition<std_msgs::Header>::value() + "\n" +
                                  std::string(80, '=') + "\nMSG: " + Tag::package + "/Event\n" + Tag::event_msg;
  return text;
}
template <class Tag>
const std::string& event_type() {
  static const std::string s = std::string(Tag::package) + "/Event";
  return s;
}
template <class Tag>
const std::string& event_array_type() {
  static const std::string s = std::string(Tag::package) + "/EventArray";
  return s;
}

}  // namespace twist::io::rosmsg

namespace ros {
namespace message_traits {

template <class Tag>
struct IsMessage<twist::io::rosmsg::EventT<Tag>> : TrueType {};
template <class Tag>
struct IsFixedSize<twist::io::rosmsg::EventT<Tag>> : TrueType {};
template <class Tag>
struct MD5Sum<twist::io::rosmsg::EventT<Tag>> {
  static const char* value() { return twist::io::rosmsg::kEventMd5; }
  static const char* value(const twist::io::rosmsg::EventT<Tag>&) { return value(); }
};
template <class Tag>
struct DataType<twist::io::rosmsg::EventT<Tag>> {
  static const char* value() { return twist::io::rosmsg::event_type<Tag>().c_str(); }
  static const char* value(const twist::io::rosmsg::EventT<Tag>&) { return value(); }
};
template <class Tag>
struct Definition<twist::io::rosmsg::EventT<Tag>> {
  static const char* value() { return Tag::event_msg; }
  static const char* value(const twist::io::rosmsg::EventT<Tag>&) { return value(); }
};

template <class Tag>
struct IsMessage<twist::io::rosmsg::EventArrayT<Tag>> : TrueType {};
template <class Tag>
struct HasHeader<twist::io::rosmsg::EventArrayT<Tag>> : TrueType {};
template <class Tag>
struct MD5Sum<twist::io::rosmsg::EventArrayT<Tag>> {
  static const char* value() { return twist::io::rosmsg::kEventArrayMd5; }
  static const char* value(const twist::io::rosmsg::EventArrayT<Tag>&) { return value(); }
};
template <class Tag>
struct DataType<twist::io::rosmsg::EventArrayT<Tag>> {
  static const char* value() { return twist::io::rosmsg::event_array_type<Tag>().c_str(); }
  static const char* value(const twist::io::rosmsg::EventArrayT<Tag>&) { return value(); }
};
template <class Tag>
struct Definition<twist::io::rosmsg::EventArrayT<Tag>> {
  static const char* value() { return twist::io::rosmsg::event_array_definition<Tag>().c_str(); }
  static const char* value(const twist::io::rosmsg::EventArrayT<Tag>&) { return value(); }
};

}  // namespace message_traits

namespace serialization {

template <class Tag>
struct Serializer<twist::io::rosmsg::EventT<Tag>> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.x);
    stream.next(m.y);
    stream.next(m.ts);
    stream.next(m.polarity);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};

template <class Tag>
struct Serializer<twist::io::rosmsg::EventArrayT<Tag>> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.header);
    stream.next(m.height);
    stream.next(m.width);
    stream.next(m.events);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};

}  // namespace serialization
}  // namespace ros
