//! The FMI 2.0 rows.
use keso_asmc::fmi::model::Model;

use super::Case;

pub fn cases<M: Model>() -> Vec<Case<M>> {
    Vec::new()
}
