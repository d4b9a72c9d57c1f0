//! Port declarations: what a subsystem consumes and produces.

/// The kind (and therefore the flat length) of a port value.
///
/// Every port value travels as a flat `f64` slice; the layouts of the structured kinds are fixed
/// here so that producers and consumers agree without conversion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PortKind {
    /// One number.
    Scalar,
    /// A vector of fixed length.
    Vector(usize),
    /// Rigid-body motion of `n` frames, each laid out as [`crate::rigid::MOTION_LEN`] numbers:
    /// position (3, m), orientation quaternion (w, x, y, z), translational velocity (3, m/s),
    /// angular velocity (3, rad/s), translational acceleration (3, m/s^2), angular acceleration
    /// (3, rad/s^2); all vectors in inertial (earth-frame) components.
    Motion(usize),
    /// Loads on `n` frames, each laid out as force (3, N) then moment (3, N m) about the frame
    /// origin, in inertial components.
    Loads(usize),
}

impl PortKind {
    /// Number of `f64` values a port of this kind carries.
    pub fn len(&self) -> usize {
        match *self {
            PortKind::Scalar => 1,
            PortKind::Vector(n) => n,
            PortKind::Motion(n) => n * crate::rigid::MOTION_LEN,
            PortKind::Loads(n) => n * crate::rigid::LOADS_LEN,
        }
    }

    /// True for a zero-length port (a vector of length 0).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl std::fmt::Display for PortKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PortKind::Scalar => write!(f, "scalar"),
            PortKind::Vector(n) => write!(f, "vector[{n}]"),
            PortKind::Motion(n) => write!(f, "motion[{n} frame(s)]"),
            PortKind::Loads(n) => write!(f, "loads[{n} frame(s)]"),
        }
    }
}

/// Unit label used for the structured kinds, whose component units are fixed by the layout.
pub const SI_LAYOUT: &str = "SI";

/// The declaration of one input or output port.
#[derive(Clone, Debug, PartialEq)]
pub struct PortSpec {
    /// Port name, unique within the subsystem's inputs (or outputs), e.g. `"platform_motion"`.
    pub name: String,
    /// Kind and size.
    pub kind: PortKind,
    /// SI unit of scalar/vector components (`"m"`, `"rad/s"`, `"N m"`, `"-"` ...); [`SI_LAYOUT`] for
    /// motion and loads. Connected ports must carry the same unit.
    pub unit: String,
    /// Frame or point the value refers to, when it matters (e.g. `"platform reference point"`).
    pub frame: String,
    /// Typical magnitude of one component, used to scale Newton residuals and finite differences.
    pub nominal: f64,
    /// One line for humans.
    pub description: String,
}

impl PortSpec {
    /// A port with the given name, kind and unit; frame empty, nominal 1.
    pub fn new(name: impl Into<String>, kind: PortKind, unit: impl Into<String>) -> Self {
        PortSpec {
            name: name.into(),
            kind,
            unit: unit.into(),
            frame: String::new(),
            nominal: 1.0,
            description: String::new(),
        }
    }
    /// A motion port for `n` frames.
    pub fn motion(name: impl Into<String>, n: usize) -> Self {
        Self::new(name, PortKind::Motion(n), SI_LAYOUT)
    }
    /// A loads port for `n` frames.
    pub fn loads(name: impl Into<String>, n: usize) -> Self {
        Self::new(name, PortKind::Loads(n), SI_LAYOUT)
    }
    /// Sets the frame description.
    pub fn at(mut self, frame: impl Into<String>) -> Self {
        self.frame = frame.into();
        self
    }
    /// Sets the nominal magnitude.
    pub fn nominal(mut self, nominal: f64) -> Self {
        self.nominal = nominal;
        self
    }
    /// Sets the description.
    pub fn describe(mut self, text: impl Into<String>) -> Self {
        self.description = text.into();
        self
    }
}

/// Read-only view of a set of port values stored back to back in one buffer.
#[derive(Clone, Copy, Debug)]
pub struct PortValues<'a> {
    data: &'a [f64],
    offsets: &'a [usize],
}

impl<'a> PortValues<'a> {
    /// `offsets` has one more entry than there are ports; port `i` is `data[offsets[i]..offsets[i+1]]`.
    pub fn new(data: &'a [f64], offsets: &'a [usize]) -> Self {
        debug_assert!(offsets.last().copied().unwrap_or(0) <= data.len());
        PortValues { data, offsets }
    }
    /// The value of port `i` (index in the subsystem's declaration order).
    pub fn port(&self, i: usize) -> &'a [f64] {
        &self.data[self.offsets[i]..self.offsets[i + 1]]
    }
    /// Number of ports.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    /// True when there are no ports.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// All values, flat.
    pub fn flat(&self) -> &'a [f64] {
        self.data
    }
}

/// Mutable view of a set of port values stored back to back in one buffer.
#[derive(Debug)]
pub struct PortValuesMut<'a> {
    data: &'a mut [f64],
    offsets: &'a [usize],
}

impl<'a> PortValuesMut<'a> {
    /// See [`PortValues::new`].
    pub fn new(data: &'a mut [f64], offsets: &'a [usize]) -> Self {
        PortValuesMut { data, offsets }
    }
    /// The value of port `i`, to be written.
    pub fn port(&mut self, i: usize) -> &mut [f64] {
        let (a, b) = (self.offsets[i], self.offsets[i + 1]);
        &mut self.data[a..b]
    }
    /// Number of ports.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    /// True when there are no ports.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Offsets for a list of port specs, as used by [`PortValues`].
pub fn port_offsets(specs: &[PortSpec]) -> Vec<usize> {
    let mut offsets = Vec::with_capacity(specs.len() + 1);
    let mut at = 0;
    offsets.push(0);
    for s in specs {
        at += s.kind.len();
        offsets.push(at);
    }
    offsets
}
