//! Reading and writing files: atomic writes ([`atomic`]), measurement CSV
//! ([`csv`]) and the TOML artefacts, one module per file
//! ([`inverse_file`], [`plant_file`], [`pid_file`], [`controller_file`],
//! [`rig_file`]) over the one [`Artefact`](toml::Artefact) trait
//! ([`toml`]): `PlantFile::read(path)`, `params.write(path, comment)`.

pub mod atomic;
pub mod controller_file;
pub mod csv;
pub mod inverse_file;
pub mod pid_file;
pub mod plant_file;
pub mod rig_file;
pub mod toml;
