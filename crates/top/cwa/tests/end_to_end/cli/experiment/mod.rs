//! `cwa experiment`: a study run, analysed and swept (`run`), served to
//! a person (`serve`), and fitted to its recordings (`fit`).

mod fit;
mod resume;
mod run;
mod serve;
