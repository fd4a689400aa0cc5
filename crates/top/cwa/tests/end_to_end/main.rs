//! The `cwa` binary's end-to-end tests in one test binary (one link of
//! the dependencies they share): the layout's rules (`architecture`),
//! the command line (`cli`), the GUI in a
//! real browser (`gui`), attacks on every way in (`hostile`), how the
//! servers listen (`listen`), a relay in the middle of the link (`relay`),
//! the files a session keeps against planted links (`files`), the served
//! chair (`live`), a link that jitters and stalls (`jitter`) and the ROS 2
//! node (`ros2`). Each spawns `cwa` itself.

mod architecture;
mod cli;
mod files;
mod gui;
mod hostile;
mod jitter;
mod listen;
mod live;
mod relay;
mod ros2;
mod support;
