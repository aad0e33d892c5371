"""ROS 2 message definitions recorded by rotor_hht, available without ROS.

The ``.msg`` texts below are verbatim copies (byte for byte, including trailing
blanks and the final newline) of the files installed by the ROS 2 Jazzy
interface packages (``share/<pkg>/msg/<Type>.msg`` of std_msgs 5.3.6,
diagnostic_msgs 5.3.6, sensor_msgs 5.3.6, builtin_interfaces 2.0.3,
rosgraph_msgs 2.0.3).  ``tests/test_mcap_io.py`` checks they still equal the
installed files when those are present.

``full_text(type_name)`` builds the *complete message definition* that rosbag2
stores as the MCAP schema (encoding ``ros2msg``), exactly as
``rosbag2_cpp::LocalMessageDefinitionSource::get_full_text`` does in Jazzy:
the type's own text, then for every dependency not yet emitted (depth first,
dependencies of one text in sorted order) ``"\\n"`` + 80 ``=`` + ``"\\n"`` +
``"MSG: <pkg>/<Type>\\n"`` + that dependency's text.  The dependency names are
spelled as in the field declaration (``std_msgs/Header``), relative names are
prefixed with the package of the text they appear in.

``TYPE_HASHES`` are the RIHS01 type-description hashes of the same interface
packages (from ``share/<pkg>/msg/<Type>.json``); rosbag2 Jazzy writes them as
the ``topic_type_hash`` channel metadata.
"""
from __future__ import annotations

import re

__all__ = [
    "MSG_TEXTS", "TYPE_HASHES", "DELIMITER", "PRIMITIVE_TYPES", "RECORDED_TYPES",
    "normalize_type", "known_types", "msg_text", "dependencies", "full_text", "type_hash",
]

#: Types the project records (the keys of MSG_TEXTS also contain their dependencies).
RECORDED_TYPES = (
    "std_msgs/msg/Float64MultiArray",
    "diagnostic_msgs/msg/DiagnosticArray",
    "sensor_msgs/msg/Image",
    "std_msgs/msg/String",
    "rosgraph_msgs/msg/Clock",
)

DELIMITER = "=" * 80 + "\n"

PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8",
    "int16", "uint16", "int32", "uint32", "int64", "uint64", "string",
})

# The regular expression rosbag2 uses to find the field types of a .msg text.
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_2 = re.compile(rf"^({_NAME})/({_NAME})$")
_TYPE_3 = re.compile(rf"^({_NAME})/({_NAME})/({_NAME})$")

# fmt: off
MSG_TEXTS: dict[str, str] = {
    'builtin_interfaces/msg/Time': (
        '# This message communicates ROS Time defined here:\n'
        '# https://design.ros2.org/articles/clock_and_time.html\n'
        '\n'
        '# The seconds component, valid over all int32 values.\n'
        'int32 sec\n'
        '\n'
        '# The nanoseconds component, valid in the range [0, 1e9), to be added to the seconds component. \n'
        '# e.g.\n'
        '# The time -1.7 seconds is represented as {sec: -2, nanosec: 3e8}\n'
        '# The time 1.7 seconds is represented as {sec: 1, nanosec: 7e8}\n'
        'uint32 nanosec\n'
    ),
    'builtin_interfaces/msg/Duration': (
        '# Duration defines a period between two time points.\n'
        '# Messages of this datatype are of ROS Time following this design:\n'
        '# https://design.ros2.org/articles/clock_and_time.html\n'
        '\n'
        '# The seconds component, valid over all int32 values.\n'
        'int32 sec\n'
        '\n'
        '# The nanoseconds component, valid in the range [0, 1e9), to be added to the seconds component. \n'
        '# e.g.\n'
        '# The duration -1.7 seconds is represented as {sec: -2, nanosec: 3e8}\n'
        '# The duration 1.7 seconds is represented as {sec: 1, nanosec: 7e8}\n'
        'uint32 nanosec\n'
    ),
    'std_msgs/msg/Header': (
        '# Standard metadata for higher-level stamped data types.\n'
        '# This is generally used to communicate timestamped data\n'
        '# in a particular coordinate frame.\n'
        '\n'
        '# Two-integer timestamp that is expressed as seconds and nanoseconds.\n'
        'builtin_interfaces/Time stamp\n'
        '\n'
        '# Transform frame with which this data is associated.\n'
        'string frame_id\n'
    ),
    'std_msgs/msg/String': (
        '# This was originally provided as an example message.\n'
        '# It is deprecated as of Foxy\n'
        '# It is recommended to create your own semantically meaningful message.\n'
        '# However if you would like to continue using this please use the equivalent in example_msgs.\n'
        '\n'
        'string data\n'
    ),
    'std_msgs/msg/MultiArrayDimension': (
        '# This was originally provided as an example message.\n'
        '# It is deprecated as of Foxy\n'
        '# It is recommended to create your own semantically meaningful message.\n'
        '# However if you would like to continue using this please use the equivalent in example_msgs.\n'
        '\n'
        'string label   # label of given dimension\n'
        'uint32 size    # size of given dimension (in type units)\n'
        'uint32 stride  # stride of given dimension\n'
    ),
    'std_msgs/msg/MultiArrayLayout': (
        '# This was originally provided as an example message.\n'
        '# It is deprecated as of Foxy\n'
        '# It is recommended to create your own semantically meaningful message.\n'
        '# However if you would like to continue using this please use the equivalent in example_msgs.\n'
        '\n'
        '# The multiarray declares a generic multi-dimensional array of a\n'
        '# particular data type.  Dimensions are ordered from outer most\n'
        '# to inner most.\n'
        '#\n'
        '# Accessors should ALWAYS be written in terms of dimension stride\n'
        '# and specified outer-most dimension first.\n'
        '#\n'
        '# multiarray(i,j,k) = data[data_offset + dim_stride[1]*i + dim_stride[2]*j + k]\n'
        '#\n'
        '# A standard, 3-channel 640x480 image with interleaved color channels\n'
        '# would be specified as:\n'
        '#\n'
        '# dim[0].label  = "height"\n'
        '# dim[0].size   = 480\n'
        '# dim[0].stride = 3*640*480 = 921600  (note dim[0] stride is just size of image)\n'
        '# dim[1].label  = "width"\n'
        '# dim[1].size   = 640\n'
        '# dim[1].stride = 3*640 = 1920\n'
        '# dim[2].label  = "channel"\n'
        '# dim[2].size   = 3\n'
        '# dim[2].stride = 3\n'
        '#\n'
        '# multiarray(i,j,k) refers to the ith row, jth column, and kth channel.\n'
        '\n'
        'MultiArrayDimension[] dim # Array of dimension properties\n'
        'uint32 data_offset        # padding bytes at front of data\n'
    ),
    'std_msgs/msg/Float64MultiArray': (
        '# This was originally provided as an example message.\n'
        '# It is deprecated as of Foxy\n'
        '# It is recommended to create your own semantically meaningful message.\n'
        '# However if you would like to continue using this please use the equivalent in example_msgs.\n'
        '\n'
        '# Please look at the MultiArrayLayout message definition for\n'
        '# documentation on all multiarrays.\n'
        '\n'
        'MultiArrayLayout  layout        # specification of data layout\n'
        'float64[]         data          # array of data\n'
    ),
    'diagnostic_msgs/msg/KeyValue': (
        '# What to label this value when viewing.\n'
        'string key\n'
        '# A value to track over time.\n'
        'string value\n'
    ),
    'diagnostic_msgs/msg/DiagnosticStatus': (
        '# This message holds the status of an individual component of the robot.\n'
        '\n'
        '# Possible levels of operations.\n'
        'byte OK=0\n'
        'byte WARN=1\n'
        'byte ERROR=2\n'
        'byte STALE=3\n'
        '\n'
        '# Level of operation enumerated above.\n'
        'byte level\n'
        '# A description of the test/component reporting.\n'
        'string name\n'
        '# A description of the status.\n'
        'string message\n'
        '# A hardware unique string.\n'
        'string hardware_id\n'
        '# An array of values associated with the status.\n'
        'KeyValue[] values\n'
        '\n'
    ),
    'diagnostic_msgs/msg/DiagnosticArray': (
        '# This message is used to send diagnostic information about the state of the robot.\n'
        'std_msgs/Header header # for timestamp\n'
        'DiagnosticStatus[] status # an array of components being reported on\n'
    ),
    'sensor_msgs/msg/Image': (
        '# This message contains an uncompressed image\n'
        '# (0, 0) is at top-left corner of image\n'
        '\n'
        'std_msgs/Header header # Header timestamp should be acquisition time of image\n'
        '                             # Header frame_id should be optical frame of camera\n'
        '                             # origin of frame should be optical center of cameara\n'
        '                             # +x should point to the right in the image\n'
        '                             # +y should point down in the image\n'
        '                             # +z should point into to plane of the image\n'
        '                             # If the frame_id here and the frame_id of the CameraInfo\n'
        '                             # message associated with the image conflict\n'
        '                             # the behavior is undefined\n'
        '\n'
        'uint32 height                # image height, that is, number of rows\n'
        'uint32 width                 # image width, that is, number of columns\n'
        '\n'
        '# The legal values for encoding are in file include/sensor_msgs/image_encodings.hpp\n'
        '# If you want to standardize a new string format, join\n'
        '# ros-users@lists.ros.org and send an email proposing a new encoding.\n'
        '\n'
        'string encoding       # Encoding of pixels -- channel meaning, ordering, size\n'
        '                      # taken from the list of strings in include/sensor_msgs/image_encodings.hpp\n'
        '\n'
        'uint8 is_bigendian    # is this data bigendian?\n'
        'uint32 step           # Full row length in bytes\n'
        'uint8[] data          # actual matrix data, size is (step * rows)\n'
    ),
    'rosgraph_msgs/msg/Clock': (
        '# This message communicates the current time.\n'
        '#\n'
        '# For more information, see https://design.ros2.org/articles/clock_and_time.html.\n'
        'builtin_interfaces/Time clock\n'
    ),
}

TYPE_HASHES: dict[str, str] = {
    'builtin_interfaces/msg/Time': 'RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197',
    'builtin_interfaces/msg/Duration': 'RIHS01_e8d009f659816f758b75334ee1a9ca5b5c0b859843261f14c7f937349599d93b',
    'std_msgs/msg/Header': 'RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01',
    'std_msgs/msg/String': 'RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18',
    'std_msgs/msg/MultiArrayDimension': 'RIHS01_5e773a60a4c7fc8a54985f307c7837aa2994252a126c301957a24e31282c9cbe',
    'std_msgs/msg/MultiArrayLayout': 'RIHS01_4c66e6f78e740ac103a94cf63259f968e48c617e7699e829b63c21a5cb50dac6',
    'std_msgs/msg/Float64MultiArray': 'RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f',
    'diagnostic_msgs/msg/KeyValue': 'RIHS01_d68081eaa540288c5440753baecef0c4e16e81a5f78ad68902ded5100413bb42',
    'diagnostic_msgs/msg/DiagnosticStatus': 'RIHS01_b0e3e692ea2d54a8af2f4ef1930e81556a2db55216b771f8a7d2724ed47bf0e4',
    'diagnostic_msgs/msg/DiagnosticArray': 'RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e',
    'sensor_msgs/msg/Image': 'RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47',
    'rosgraph_msgs/msg/Clock': 'RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564',
}
# fmt: on


def normalize_type(type_name: str) -> str:
    """``"std_msgs/Header"`` or ``"std_msgs/msg/Header"`` -> ``"std_msgs/msg/Header"``.

    Raises ValueError for a name that is not ``pkg/Type`` or ``pkg/msg/Type``.
    """
    m = _TYPE_2.match(type_name)
    if m:
        return f"{m.group(1)}/msg/{m.group(2)}"
    m = _TYPE_3.match(type_name)
    if m:
        return type_name
    raise ValueError(
        f"message type name {type_name!r} is not understood; "
        "allowed: 'pkg/msg/Type' or 'pkg/Type'"
    )


def known_types() -> tuple[str, ...]:
    """All types whose .msg text is embedded here (sorted)."""
    return tuple(sorted(MSG_TEXTS))


def msg_text(type_name: str) -> str:
    """The verbatim .msg text of one embedded type."""
    key = normalize_type(type_name)
    try:
        return MSG_TEXTS[key]
    except KeyError:
        raise KeyError(
            f"no embedded message definition for {type_name!r}; known: {', '.join(known_types())}"
        ) from None


def dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a .msg text, as rosbag2 finds them (sorted, unique)."""
    deps = set()
    for m in _MSG_FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in PRIMITIVE_TYPES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)


def full_text(type_name: str) -> str:
    """The complete ``ros2msg`` definition of *type_name*, as rosbag2 Jazzy writes it."""
    root = normalize_type(type_name)
    seen: set[str] = set()

    def rec(name: str, depth: int) -> str:
        if depth <= 0:
            raise RuntimeError(f"maximum recursion depth resolving the definition of {root}")
        norm = normalize_type(name)
        text = msg_text(norm)
        out = text
        for dep in dependencies(text, norm.split("/", 1)[0]):
            if dep in seen:
                continue
            seen.add(dep)
            out += "\n" + DELIMITER + "MSG: " + dep + "\n" + rec(dep, depth - 1)
        return out

    return rec(root, 50)


def type_hash(type_name: str) -> str:
    """RIHS01 hash of an embedded type ('' if unknown)."""
    return TYPE_HASHES.get(normalize_type(type_name), "")
