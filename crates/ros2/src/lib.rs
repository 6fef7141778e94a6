//! The rhythm daemon as a ROS 2 node (`rhythm daemon --ros2`): pure Rust on RustDDS through
//! `ros2-client`, no ROS installation, standard message types only.
//!
//! | topic | type | direction |
//! |---|---|---|
//! | `joint_states` | `sensor_msgs/msg/JointState` | out, each tick with a joint state: the measured joints |
//! | `rhythm/joint_targets` | `sensor_msgs/msg/JointState` | out, each tick that sends targets: positions and velocities |
//! | `rhythm/clocks` | `std_msgs/msg/Float64MultiArray` | out, each tick: Ω (rad/s), Φ (rad), locked (1/0) per clock |
//! | `rhythm/mode` | `std_msgs/msg/String` | out, each tick: `learn`, `replay`, `hold` |
//! | `rhythm/demonstration` | `std_msgs/msg/Float64MultiArray` | in: one value per DOF, in `daemon.input.dofs` order |
//! | `rhythm/set_mode` | `std_msgs/msg/String` | in, with `daemon.ros2.control` only: `learn`, `replay`, `hold` |
//!
//! Topics sit under `daemon.ros2.namespace`; joint names are the robot model's. The node's threads
//! are fed by the loop's tap ([`rhythm_daemon::tap`]) and never hold the loop up.

pub mod demux;
pub mod msg;
pub mod node;

pub use node::{Ros2Error, RunningNode, Settings, Stats, start};
