//! Interreflected light of a box room of Lambertian surfaces (in progress).
