//! `cfsrad engine install|path|check`.

use crate::engine::{cfsrad_home, install_pin, Engine, Pin, Source};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub action: Action,
}

#[derive(clap::Subcommand, Debug)]
pub enum Action {
    /// Install the pinned engine (Radiance 6.0a from pyradiance 1.3.1) into $CFSRAD_HOME.
    Install,
    /// Print the root (bin/, lib/) of the engine cfsrad uses.
    Path,
    /// Run `rtrace -version` with the engine cfsrad uses and print its line.
    Check,
}

pub fn run(args: Args) -> anyhow::Result<i32> {
    match args.action {
        Action::Install => {
            let root = install_pin(&Pin::builtin(), &cfsrad_home())?;
            println!("{}", root.display());
        }
        Action::Path => {
            let e = Engine::ensure()?;
            match e.root() {
                Some(r) => println!("{}", r.display()),
                None => println!("{}", e.bin_dir().display()),
            }
        }
        Action::Check => {
            let e = Engine::ensure()?;
            let v = e.checked_version()?;
            println!("{v}");
            let pin = Pin::builtin();
            if *e.source() == Source::Pin && v != pin.version_line {
                anyhow::bail!("the pinned engine printed '{v}', expected '{}'; reinstall with `cfsrad engine install`", pin.version_line);
            }
        }
    }
    Ok(0)
}
