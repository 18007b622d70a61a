//! The elements of the WindowElement format that the reader acts on, and what it keeps of
//! an AngleBasis or a WavelengthDataBlock until the element closes.

use crate::bsdf::Direction;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Tag {
    Material,
    Name,
    Manufacturer,
    DeviceType,
    Thickness,
    Width,
    Height,
    DataDefinition,
    IncidentDataStructure,
    AngleBasis,
    AngleBasisName,
    AngleBasisBlock,
    Theta,
    NPhis,
    LowerTheta,
    UpperTheta,
    WavelengthData,
    Wavelength,
    WavelengthDataBlock,
    WavelengthDataDirection,
    ColumnAngleBasis,
    RowAngleBasis,
    ScatteringData,
    Other,
}

pub(super) fn tag_of(name: &str) -> Tag {
    match name {
        "Material" => Tag::Material,
        "Name" => Tag::Name,
        "Manufacturer" => Tag::Manufacturer,
        "DeviceType" => Tag::DeviceType,
        "Thickness" => Tag::Thickness,
        "Width" => Tag::Width,
        "Height" => Tag::Height,
        "DataDefinition" => Tag::DataDefinition,
        "IncidentDataStructure" => Tag::IncidentDataStructure,
        "AngleBasis" => Tag::AngleBasis,
        "AngleBasisName" => Tag::AngleBasisName,
        "AngleBasisBlock" => Tag::AngleBasisBlock,
        "Theta" => Tag::Theta,
        "nPhis" => Tag::NPhis,
        "LowerTheta" => Tag::LowerTheta,
        "UpperTheta" => Tag::UpperTheta,
        "WavelengthData" => Tag::WavelengthData,
        "Wavelength" => Tag::Wavelength,
        "WavelengthDataBlock" => Tag::WavelengthDataBlock,
        "WavelengthDataDirection" => Tag::WavelengthDataDirection,
        "ColumnAngleBasis" => Tag::ColumnAngleBasis,
        "RowAngleBasis" => Tag::RowAngleBasis,
        "ScatteringData" => Tag::ScatteringData,
        _ => Tag::Other,
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Layout {
    Columns,
    Rows,
}

#[derive(Default)]
pub(super) struct BasisBlock {
    pub(super) nphis: Option<(usize, usize)>,
    pub(super) lower: Option<(f64, usize)>,
    pub(super) upper: Option<(f64, usize)>,
    pub(super) at: usize,
}

#[derive(Default)]
pub(super) struct PendingBasis {
    pub(super) name: Option<String>,
    pub(super) blocks: Vec<BasisBlock>,
    pub(super) at: usize,
}

pub(super) struct PendingBlock {
    pub(super) direction: Option<Direction>,
    pub(super) cols: Option<(String, usize)>,
    pub(super) rows: Option<(String, usize)>,
    pub(super) values: Vec<f64>,
    pub(super) data_at: Option<usize>,
    /// Offset of the value that made the count exceed what the bases allow.
    pub(super) first_extra: Option<usize>,
    pub(super) expected: Option<usize>,
    pub(super) at: usize,
}
