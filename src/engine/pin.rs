//! The engine pin, `radiance-src/engine.toml`, compiled in.

use serde::Deserialize;

const PIN_TOML: &str = include_str!("../../radiance-src/engine.toml");

#[derive(Debug, Clone, Deserialize)]
pub struct Pin {
    pub id: String,
    pub radiance_version: String,
    pub package: String,
    pub package_version: String,
    pub version_line: String,
    pub bin_prefix: String,
    pub lib_prefix: String,
    #[serde(skip)]
    pub wheels: Vec<Wheel>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Wheel {
    pub os: String,
    pub arch: String,
    pub platform: String,
    pub python_version: String,
    pub implementation: String,
    pub file: String,
    pub sha256: String,
}

#[derive(Deserialize)]
struct PinFile {
    engine: Pin,
    wheel: Vec<Wheel>,
}

impl Pin {
    /// The pin this build of cfsrad was made with.
    pub fn builtin() -> Pin {
        let f: PinFile = toml::from_str(PIN_TOML).expect("radiance-src/engine.toml is valid");
        let mut p = f.engine;
        p.wheels = f.wheel;
        p
    }

    /// The wheel for this machine, if the pin has one.
    pub fn wheel_for_host(&self) -> Option<&Wheel> {
        self.wheels.iter().find(|w| w.os == std::env::consts::OS && w.arch == std::env::consts::ARCH)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn pin_parses() {
        let p = super::Pin::builtin();
        assert_eq!(p.radiance_version, "6.0a");
        assert!(p.wheels.iter().any(|w| w.platform == "manylinux_2_28_x86_64" && w.sha256.len() == 64));
    }
}
