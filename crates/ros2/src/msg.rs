//! The standard ROS 2 message types the node speaks, as their CDR layout (field order and types
//! of the `.msg` definitions), so that every ROS tool decodes them without rhythm's packages.

use ros2_client::{Message, MessageTypeName};
use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds since the Unix epoch.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after the Unix epoch (saturating at the year 2038).
    pub fn from_ns(ns: u64) -> Self {
        let sec = i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX);
        Self {
            sec,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds since the Unix epoch (0 for a time before it).
    pub fn to_ns(self) -> u64 {
        u64::try_from(self.sec)
            .unwrap_or(0)
            .saturating_mul(1_000_000_000)
            .saturating_add(u64::from(self.nanosec))
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The coordinate frame.
    pub frame_id: String,
}

/// `sensor_msgs/msg/JointState`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp and frame.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions (rad).
    pub position: Vec<f64>,
    /// Velocities (rad/s).
    pub velocity: Vec<f64>,
    /// Efforts (N·m); empty when not measured.
    pub effort: Vec<f64>,
}

impl Message for JointState {}

/// `std_msgs/msg/MultiArrayDimension`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// What the dimension indexes.
    pub label: String,
    /// Its length.
    pub size: u32,
    /// Elements spanned by one step of the enclosing dimension.
    pub stride: u32,
}

/// `std_msgs/msg/MultiArrayLayout`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// The dimensions, outermost first.
    pub dim: Vec<MultiArrayDimension>,
    /// Elements before the first one.
    pub data_offset: u32,
}

/// `std_msgs/msg/Float64MultiArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    /// The layout of `data`.
    pub layout: MultiArrayLayout,
    /// The values.
    pub data: Vec<f64>,
}

impl Message for Float64MultiArray {}

/// `std_msgs/msg/String`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

impl Message for StringMsg {}

/// `sensor_msgs/msg/JointState`'s type name (`sensor_msgs::msg::dds_::JointState_` on DDS).
pub fn joint_state_type() -> MessageTypeName {
    MessageTypeName::new("sensor_msgs", "JointState")
}

/// `std_msgs/msg/Float64MultiArray`'s type name.
pub fn float64_multi_array_type() -> MessageTypeName {
    MessageTypeName::new("std_msgs", "Float64MultiArray")
}

/// `std_msgs/msg/String`'s type name.
pub fn string_type() -> MessageTypeName {
    MessageTypeName::new("std_msgs", "String")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_splits_nanoseconds_and_saturates() {
        let t = Time::from_ns(1_766_000_000_123_456_789);
        assert_eq!((t.sec, t.nanosec), (1_766_000_000, 123_456_789));
        assert_eq!(t.to_ns(), 1_766_000_000_123_456_789);
        assert_eq!(Time::from_ns(u64::MAX).sec, i32::MAX);
        assert_eq!(
            Time {
                sec: -1,
                nanosec: 5
            }
            .to_ns(),
            5
        );
    }

    #[test]
    fn type_names_are_the_ros2_dds_names() {
        assert_eq!(
            joint_state_type().dds_msg_type(),
            "sensor_msgs::msg::dds_::JointState_"
        );
        assert_eq!(
            float64_multi_array_type().dds_msg_type(),
            "std_msgs::msg::dds_::Float64MultiArray_"
        );
        assert_eq!(string_type().dds_msg_type(), "std_msgs::msg::dds_::String_");
    }
}
