"""The event-camera message types twist defines by hand (estimator/io/rosbag/event_msgs.h), as
genmsg makes them from the upstream .msg texts: MD5 sums and full definitions (what a bag's
connection header holds and what ROS tools check), and genpy classes built from them.

Run as a script with the path of the tool rosbag_msgdefs (it prints twist's C++ values): checks
that both agree.
"""
import os
import subprocess
import sys
import tempfile

import genmsg.gentools
import genmsg.msg_loader
import genpy.dynamic
import std_msgs.msg

# The upstream .msg files: uzh-rpg/rpg_dvs_ros dvs_msgs/msg/*.msg, prophesee_ros_wrapper
# prophesee_event_msgs/msg/*.msg (EventArray's fields; its comments do not change the MD5).
MSGS = {
    "dvs_msgs": {
        "Event": "# A DVS event\nuint16 x\nuint16 y\ntime ts\nbool polarity\n",
        "EventArray": "# This message contains an array of events\n# (0, 0) is at top-left corner of image\n#\n\n"
                      "Header header\n\n"
                      "uint32 height         # image height, that is, number of rows\n"
                      "uint32 width          # image width, that is, number of columns\n\n"
                      "# an array of events\nEvent[] events\n",
    },
    "prophesee_event_msgs": {
        "Event": "# A single event message\nuint16 x\nuint16 y\ntime ts\nbool polarity\n",
        "EventArray": "Header header\nuint32 height\nuint32 width\nEvent[] events\n",
    },
}


def genmsg_md5_and_text(pkg, name):
    """genmsg's MD5 sum and full text of pkg/name, from the .msg files above (std_msgs/Header
    from Debian's python3-std-msgs)."""
    with tempfile.TemporaryDirectory() as d:
        os.makedirs(f"{d}/{pkg}/msg")
        for n, text in MSGS[pkg].items():
            with open(f"{d}/{pkg}/msg/{n}.msg", "w") as f:
                f.write(text)
        ctx = genmsg.msg_loader.MsgContext.create_default()
        hdr = genmsg.msg_loader.load_msg_from_string(ctx, std_msgs.msg.Header._full_text, "std_msgs/Header")
        ctx.register("std_msgs/Header", hdr)
        ctx.set_depends("std_msgs/Header", [])
        spec = genmsg.msg_loader.load_msg_from_file(ctx, f"{d}/{pkg}/msg/{name}.msg", f"{pkg}/{name}")
        genmsg.msg_loader.load_depends(ctx, spec, {pkg: [f"{d}/{pkg}/msg"]})
        return genmsg.gentools.compute_md5(ctx, spec), genmsg.gentools.compute_full_text(ctx, spec)


def message_class(pkg, name="EventArray"):
    """A genpy class of pkg/EventArray built from the definition (what rosbag does for a type it
    has no package of); it gives the Event class too."""
    _, text = genmsg_md5_and_text(pkg, name)
    classes = genpy.dynamic.generate_dynamic(f"{pkg}/{name}", text)
    return classes[f"{pkg}/{name}"], classes[f"{pkg}/Event"]


if __name__ == "__main__":
    out = subprocess.run([sys.argv[1]], check=True, capture_output=True, text=True).stdout
    # blocks: TYPE\nMD5\nLENGTH\nDEFINITION
    got, i = {}, 0
    while i < len(out):
        t, md5, n, rest = out[i:].split("\n", 3)
        got[t] = (md5, rest[:int(n)])
        i += len(t) + len(md5) + len(n) + 3 + int(n)
    bad = 0
    for pkg, types in MSGS.items():
        for name in types:
            md5, text = genmsg_md5_and_text(pkg, name)
            cmd5, ctext = got.get(f"{pkg}/{name}", (None, None))
            print(f"{pkg}/{name}: genmsg {md5}, twist {cmd5}")
            if cmd5 != md5:
                print("FAIL: MD5 differs")
                bad += 1
            if ctext != text:
                print(f"FAIL: definition differs:\n--- genmsg\n{text}\n--- twist\n{ctext}")
                bad += 1
    # and the sums the ROS world uses for dvs_msgs (rpg_dvs_ros's generated code)
    if got.get("dvs_msgs/EventArray", ("",))[0] != "5e8beee5a6c107e504c2e78903c224b8":
        print("FAIL: dvs_msgs/EventArray's MD5 is not the published 5e8beee5a6c107e504c2e78903c224b8")
        bad += 1
    sys.exit(1 if bad else 0)
