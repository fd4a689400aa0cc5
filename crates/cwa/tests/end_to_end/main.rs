//! The `cwa` binary's end-to-end tests in one test binary (one link of
//! the dependencies they share): the command line (`cli`), the GUI in a
//! real browser (`gui`), attacks on every way in (`hostile`), the served
//! chair (`live`), a link that jitters and stalls (`jitter`) and the ROS 2
//! node (`ros2`). Each spawns `cwa` itself.

mod cli;
mod gui;
mod hostile;
mod jitter;
mod live;
mod ros2;
mod support;
