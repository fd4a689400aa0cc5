//! The `cwa` binary's end-to-end tests in one test binary (one link of
//! the dependencies they share): the layout's rules (`architecture`),
//! the command line (`cli`), the GUI in a
//! real browser (`gui`), attacks on every way in (`hostile`), how the
//! servers listen (`listen`), a relay in the middle of the link (`relay`),
//! the files a session keeps against planted links (`files`), the served
//! chair (`live`), a link that jitters and stalls (`jitter`), the ROS 2
//! node (`ros2`) and the hazard log's test names (`safety_log`). Each
//! spawns `cwa` itself, or reads the repository.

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
mod safety_log;
mod support;
