"""rosbag2 bag directories (MCAP storage) written without rclpy.

:class:`BagWriter` writes a folder that ``ros2 bag``, ``rosbags`` and
``mcap_ros2`` read like one made by ``ros2 bag record -s mcap``;
:func:`message_definition` gives the ``ros2msg`` schema text of a type.
"""

from .msgdefs import canonical_type, message_definition, message_fields, search_directories
from .writer import QOS_PRESETS, BagWriter, cdr_encoder, qos_profile

__all__ = [
    "QOS_PRESETS",
    "BagWriter",
    "canonical_type",
    "cdr_encoder",
    "message_definition",
    "message_fields",
    "qos_profile",
    "search_directories",
]
