//! One module per subcommand; each has `Args` (clap) and `run(&Args) -> anyhow::Result<()>`.

pub mod bench;
pub mod compare;
pub mod drawbar;
pub mod fmu;
pub mod frf;
pub mod gltf;
pub mod mbd;
pub mod modes;
pub mod plot;
pub mod psd;
pub mod report;
pub mod run;
pub mod run_multibody;
pub mod study;
pub mod sweep;
pub mod vehicle;
pub mod verify;
