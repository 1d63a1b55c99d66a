//! Snapshots of the particle fields, as the case's `[output]` section asks: written to HDF5
//! in builds with the cargo feature `hdf5` (see [`crate::h5part`]); in builds without it a
//! case that asks for them is refused.

#[cfg(feature = "hdf5")]
pub use crate::h5part::Snapshots;

#[cfg(not(feature = "hdf5"))]
pub use without::Snapshots;

#[cfg(not(feature = "hdf5"))]
mod without {
    use std::path::Path;

    use anyhow::{Result, bail};
    use sph_core::{AnySimulation, Case, View};

    /// No snapshots can be written: this build has no HDF5.
    pub enum Snapshots {}

    impl Snapshots {
        /// Refuses a case with an `[output]` section.
        pub fn create(_: &Path, case: &Case, _: &str, _: &AnySimulation) -> Result<Option<Self>> {
            if case.output.is_some() {
                bail!(
                    "output: this sph was built without HDF5 (cargo feature `hdf5`), so it cannot write \
                     snapshots; install libhdf5-dev and build with the default features, or leave [output] out"
                );
            }
            Ok(None)
        }

        /// As [`Self::create`]: there is no series to go on with.
        pub fn resume(dir: &Path, case: &Case, text: &str, sim: &AnySimulation) -> Result<Option<Self>> {
            Self::create(dir, case, text, sim)
        }

        pub fn observe(&mut self, _: &dyn View) -> Result<bool> {
            match *self {}
        }

        pub fn finish(self, _: &AnySimulation) -> Result<()> {
            match self {}
        }
    }
}
