//! What a run writes into its output folder, for the `sph` command and the Python package
//! alike: summary.json, the case as run, profiles and the final particles as CSV
//! ([`write_all`]), and the HDF5 snapshot series with its XDMF description ([`Snapshots`]).

mod files;
pub mod hdf5;
pub mod snapshots;
pub mod xdmf;

pub use files::{write, write_all};
pub use snapshots::Snapshots;
