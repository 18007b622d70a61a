//! cfsrad: complex fenestration systems in Radiance from measured BTDF data.
//!
//! Upstream Radiance is driven as released programs ([`engine`]); everything else —
//! angle bases, BSDF matrices, the IEA 21 converter, the BSDF mode of mkillum — is here.

pub mod annual;
pub mod basis;
pub mod bench;
pub mod bsdf;
pub mod cli;
pub mod cluster;
pub mod cputime;
pub mod engine;
pub mod demo;
pub mod fsutil;
pub mod iea21;
pub mod interrupt;
pub mod mkillum;
pub mod model;
pub mod picture;
pub mod radiance;
pub mod reference;
pub mod run;
pub mod scene;
pub mod wheel;
