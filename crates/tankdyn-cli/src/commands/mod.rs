//! One module per subcommand; each has `Args` (clap) and `run(&Args) -> anyhow::Result<()>`.

pub mod bench;
pub mod compare;
pub mod frf;
pub mod load;
pub mod mbd;
pub mod modes;
pub mod multibody;
pub mod plot;
pub mod prepare;
pub mod psd;
pub mod run;
pub mod sweep;
pub mod vehicle;
pub mod verify;
