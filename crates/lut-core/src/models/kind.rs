//! The published lens models by name, as front ends offer them.

/// A lens model by name: what a front end's model choice says, and what a calibration file's
/// reader is told when the file itself cannot say (an OpenCV file's 4 coefficients).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModelKind {
    /// The ideal equidistant fisheye, r = f phi.
    Equidistant,
    /// The ideal equisolid fisheye, r = 2 f sin(phi / 2).
    Equisolid,
    /// The ideal stereographic fisheye, r = 2 f tan(phi / 2).
    Stereographic,
    /// The ideal orthographic fisheye, r = f sin(phi).
    Orthographic,
    /// OpenCV's fisheye model ([`KannalaBrandt`](super::KannalaBrandt)).
    KannalaBrandt,
    /// OpenCV's pinhole model ([`OpenCvPinhole`](super::OpenCvPinhole)).
    Opencv,
    /// The unified (Mei) model ([`Unified`](super::Unified)).
    Unified,
    /// The double-sphere model ([`DoubleSphere`](super::DoubleSphere)).
    DoubleSphere,
    /// The extended unified model ([`ExtendedUnified`](super::ExtendedUnified)).
    Eucm,
    /// OCamCalib's model ([`OCam`](super::OCam)).
    Ocam,
}

impl ModelKind {
    /// Every kind, in the order front ends list them.
    pub const ALL: [ModelKind; 10] = [
        ModelKind::Equidistant,
        ModelKind::Equisolid,
        ModelKind::Stereographic,
        ModelKind::Orthographic,
        ModelKind::KannalaBrandt,
        ModelKind::Opencv,
        ModelKind::Unified,
        ModelKind::DoubleSphere,
        ModelKind::Eucm,
        ModelKind::Ocam,
    ];

    /// The kind's name, as `lut samples --model` spells it ("kannala-brandt").
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Equidistant => "equidistant",
            ModelKind::Equisolid => "equisolid",
            ModelKind::Stereographic => "stereographic",
            ModelKind::Orthographic => "orthographic",
            ModelKind::KannalaBrandt => "kannala-brandt",
            ModelKind::Opencv => "opencv",
            ModelKind::Unified => "unified",
            ModelKind::DoubleSphere => "double-sphere",
            ModelKind::Eucm => "eucm",
            ModelKind::Ocam => "ocam",
        }
    }

    /// The kind a name (as [`name`](Self::name) spells it) names, if any.
    pub fn from_name(name: &str) -> Option<ModelKind> {
        ModelKind::ALL.into_iter().find(|k| k.name() == name)
    }
}
