//! `diagnostic_msgs`: status reports, as published on `/compare/metrics`.

use serde::{Deserialize, Serialize};

use crate::ros_message;
use crate::std_msgs::{HEADER, Header};

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct KeyValue {
    /// What the value is.
    pub key: String,
    /// The value, as text.
    pub value: String,
}
ros_message!(
    KeyValue,
    KEY_VALUE,
    "diagnostic_msgs",
    "KeyValue",
    "RIHS01_d68081eaa540288c5440753baecef0c4e16e81a5f78ad68902ded5100413bb42",
    []
);

/// `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// One of [`DiagnosticStatus::OK`], `WARN`, `ERROR`, `STALE`.
    pub level: u8,
    /// What is being reported on.
    pub name: String,
    /// A human-readable summary.
    pub message: String,
    /// Which hardware (or node) this is about.
    pub hardware_id: String,
    /// The figures.
    pub values: Vec<KeyValue>,
}
ros_message!(
    DiagnosticStatus,
    DIAGNOSTIC_STATUS,
    "diagnostic_msgs",
    "DiagnosticStatus",
    "RIHS01_b0e3e692ea2d54a8af2f4ef1930e81556a2db55216b771f8a7d2724ed47bf0e4",
    [KEY_VALUE]
);

impl DiagnosticStatus {
    /// Level: all is well.
    pub const OK: u8 = 0;
    /// Level: warning.
    pub const WARN: u8 = 1;
    /// Level: error.
    pub const ERROR: u8 = 2;
    /// Level: no recent data.
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Stamp.
    pub header: Header,
    /// The reports.
    pub status: Vec<DiagnosticStatus>,
}
ros_message!(
    DiagnosticArray,
    DIAGNOSTIC_ARRAY,
    "diagnostic_msgs",
    "DiagnosticArray",
    "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
    [HEADER, DIAGNOSTIC_STATUS]
);
