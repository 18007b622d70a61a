//! The reader: quick-xml events into a `BsdfFile`, with `file:line:col` errors.

use super::line_col;
use super::elements::{BasisBlock, Layout, PendingBasis, PendingBlock, Tag, tag_of};
use crate::basis::{Basis, Registry};
use crate::bsdf::{BsdfFile, Component, Direction, Error, Material, Matrix, Wavelength};
use quick_xml::events::Event;
use std::sync::Arc;

pub(super) struct Parser<'a, 'r> {
    text: &'a str,
    file: &'a str,
    registry: &'r mut Registry,
    stack: Vec<(Tag, usize)>,
    buf: String,
    unit: Option<(String, usize)>,
    material: Material,
    layout: Option<Layout>,
    saw_data_definition: bool,
    basis: Option<PendingBasis>,
    block: Option<BasisBlock>,
    wavelength: Option<Option<Wavelength>>,
    wdb: Option<PendingBlock>,
    components: Vec<Component>,
}

impl<'a, 'r> Parser<'a, 'r> {
    pub(super) fn new(text: &'a str, file: &'a str, registry: &'r mut Registry) -> Self {
        Parser {
            text,
            file,
            registry,
            stack: Vec::new(),
            buf: String::new(),
            unit: None,
            material: Material::default(),
            layout: None,
            saw_data_definition: false,
            basis: None,
            block: None,
            wavelength: None,
            wdb: None,
            components: Vec::new(),
        }
    }

    fn err(&self, at: usize, what: impl Into<String>) -> Error {
        let (line, col) = line_col(self.text.as_bytes(), at);
        Error::parse(self.file, line, col, what)
    }

    fn offset_of(&self, s: &str) -> Option<usize> {
        let base = self.text.as_ptr() as usize;
        let p = s.as_ptr() as usize;
        (p >= base && p + s.len() <= base + self.text.len()).then(|| p - base)
    }

    pub(super) fn run(mut self) -> Result<BsdfFile, Error> {
        let mut reader = quick_xml::Reader::from_str(self.text);
        reader.config_mut().check_end_names = true;
        let mut saw_root = false;
        loop {
            let at = reader.buffer_position() as usize;
            let ev = match reader.read_event() {
                Ok(ev) => ev,
                Err(e) => {
                    let pos = (reader.error_position() as usize).min(self.text.len());
                    return Err(self.err(pos, format!("malformed XML: {e}")));
                }
            };
            match ev {
                Event::Start(e) => {
                    saw_root = true;
                    let tag = tag_of(e.local_name().as_ref());
                    self.start(tag, at, &e)?;
                    self.stack.push((tag, at));
                }
                Event::Empty(e) => {
                    saw_root = true;
                    let tag = tag_of(e.local_name().as_ref());
                    self.start(tag, at, &e)?;
                    self.end(tag, at)?;
                }
                Event::End(_) => {
                    let (tag, start) = self.stack.pop().expect("quick-xml checks end names");
                    self.end(tag, start)?;
                }
                Event::Text(t) => {
                    let s = self.borrowed(t.into_inner(), at, "text")?;
                    self.text_event(s, at)?;
                }
                Event::CData(t) => {
                    let s = self.borrowed(t.into_inner(), at, "CDATA")?;
                    self.text_event(s, at)?;
                }
                Event::GeneralRef(r) => self.entity(r.as_ref(), r.resolve_char_ref().ok().flatten(), at)?,
                Event::Eof => break,
                _ => {}
            }
        }
        self.finish(saw_root)
    }

    /// Text borrowed from the input (so that its offset, hence line and column, is known).
    fn borrowed(&self, t: std::borrow::Cow<'a, str>, at: usize, what: &str) -> Result<&'a str, Error> {
        match t {
            std::borrow::Cow::Borrowed(s) => Ok(s),
            std::borrow::Cow::Owned(s) => Err(self.err(at, format!("unexpected {what} form '{s}'"))),
        }
    }

    /// An entity reference: a character reference or one of XML's five named entities.
    fn entity(&mut self, name: &str, char_ref: Option<char>, at: usize) -> Result<(), Error> {
        let c = char_ref.or(match name {
            "amp" => Some('&'),
            "lt" => Some('<'),
            "gt" => Some('>'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ => None,
        });
        let Some(c) = c else {
            return Err(self.err(at, format!("unknown entity reference '&{name};'")));
        };
        if self.top() == Some(Tag::ScatteringData) {
            return Err(self.err(at, "entity reference inside ScatteringData: expected numbers"));
        }
        self.buf.push(c);
        Ok(())
    }

    /// The checks at the end of the input: every element closed, BSDF data found.
    fn finish(self, saw_root: bool) -> Result<BsdfFile, Error> {
        if let Some(&(_, start)) = self.stack.last() {
            let name = self.element_name_at(start);
            return Err(self.err(self.text.len(), format!("file ends inside <{name}> (opened at {})", self.pos(start))));
        }
        if !saw_root {
            return Err(self.err(self.text.len(), "no XML element found (empty or not an XML file)"));
        }
        if self.layout.is_none() {
            return Err(Error::invalid(self.file, "missing IncidentDataStructure: no BSDF data in this file (a template?)"));
        }
        if self.components.is_empty() {
            return Err(Error::invalid(self.file, "no WavelengthDataBlock with Visible, CIE-X or CIE-Z data"));
        }
        Ok(BsdfFile { material: self.material, components: self.components })
    }

    fn pos(&self, at: usize) -> String {
        let (l, c) = line_col(self.text.as_bytes(), at);
        format!("line {l}, column {c}")
    }

    fn element_name_at(&self, at: usize) -> String {
        let rest = &self.text[at.min(self.text.len())..];
        let rest = rest.strip_prefix('<').unwrap_or(rest);
        rest.split(|c: char| c.is_whitespace() || c == '>' || c == '/').next().unwrap_or("?").to_string()
    }

    fn top(&self) -> Option<Tag> {
        self.stack.last().map(|s| s.0)
    }

    fn start(&mut self, tag: Tag, at: usize, e: &quick_xml::events::BytesStart) -> Result<(), Error> {
        self.buf.clear();
        match tag {
            Tag::Thickness | Tag::Width | Tag::Height => {
                self.unit = match e.try_get_attribute("unit") {
                    Ok(Some(a)) => {
                        let v = a
                            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                            .map_err(|er| self.err(at, format!("bad unit attribute: {er}")))?;
                        Some((v.into_owned(), at))
                    }
                    Ok(None) => None,
                    Err(er) => return Err(self.err(at, format!("bad attribute: {er}"))),
                };
            }
            Tag::DataDefinition => self.saw_data_definition = true,
            Tag::AngleBasis if self.top() == Some(Tag::DataDefinition) => {
                if self.basis.is_some() {
                    return Err(self.err(at, "AngleBasis inside another AngleBasis"));
                }
                self.basis = Some(PendingBasis { at, ..Default::default() });
            }
            Tag::AngleBasisBlock => {
                if self.basis.is_none() {
                    return Err(self.err(at, "AngleBasisBlock outside an AngleBasis"));
                }
                if self.block.is_some() {
                    return Err(self.err(at, "AngleBasisBlock inside another AngleBasisBlock"));
                }
                self.block = Some(BasisBlock { at, ..Default::default() });
            }
            Tag::WavelengthData => self.wavelength = Some(None),
            Tag::WavelengthDataBlock => {
                if self.wavelength.is_none() {
                    return Err(self.err(at, "WavelengthDataBlock outside a WavelengthData"));
                }
                if self.wdb.is_some() {
                    return Err(self.err(at, "WavelengthDataBlock inside another WavelengthDataBlock"));
                }
                self.wdb = Some(PendingBlock {
                    direction: None,
                    cols: None,
                    rows: None,
                    values: Vec::new(),
                    data_at: None,
                    first_extra: None,
                    expected: None,
                    at,
                });
            }
            Tag::ScatteringData => {
                let expected = self.wdb.as_ref().and_then(|b| {
                    let c = self.registry.get(&b.cols.as_ref()?.0)?;
                    let r = self.registry.get(&b.rows.as_ref()?.0)?;
                    Some(c.len() * r.len())
                });
                let Some(b) = self.wdb.as_mut() else {
                    return Err(self.err(at, "ScatteringData outside a WavelengthDataBlock"));
                };
                if b.data_at.is_some() {
                    return Err(self.err(at, "a second ScatteringData in the same WavelengthDataBlock"));
                }
                b.data_at = Some(at);
                b.expected = expected;
                if let Some(n) = expected {
                    b.values.reserve_exact(n);
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn text_event(&mut self, s: &'a str, at: usize) -> Result<(), Error> {
        if self.top() != Some(Tag::ScatteringData) {
            if !self.stack.is_empty() {
                self.buf.push_str(s);
            }
            return Ok(());
        }
        let base = self.offset_of(s).unwrap_or(at);
        let bytes = s.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            while i < bytes.len() && is_sep(bytes[i]) {
                i += 1;
            }
            let start = i;
            while i < bytes.len() && !is_sep(bytes[i]) {
                i += 1;
            }
            if start == i {
                break;
            }
            let tok = &s[start..i];
            let v: f32 = match tok.parse() {
                Ok(v) => v,
                Err(_) => return Err(self.err(base + start, format!("'{tok}' is not a number"))),
            };
            if !v.is_finite() {
                let what = if tok.parse::<f64>().is_ok_and(|d| d.is_finite()) {
                    format!("value {tok} is out of the range of Radiance's float")
                } else {
                    format!("value '{tok}' is not a finite number")
                };
                return Err(self.err(base + start, what));
            }
            let b = self.wdb.as_mut().expect("ScatteringData is inside a block");
            if b.expected == Some(b.values.len()) && b.first_extra.is_none() {
                b.first_extra = Some(base + start);
            }
            b.values.push(v as f64);
        }
        Ok(())
    }

    fn take_text(&mut self) -> String {
        std::mem::take(&mut self.buf).trim().to_string()
    }

    fn number(&self, s: &str, at: usize, what: &str) -> Result<f64, Error> {
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.err(at, format!("{what}: '{s}' is not a finite number"))),
        }
    }

    /// Called with the element already off the stack: `top()` is its parent.
    fn end(&mut self, tag: Tag, at: usize) -> Result<(), Error> {
        let parent = self.top();
        match tag {
            Tag::Name | Tag::Manufacturer | Tag::DeviceType | Tag::Thickness | Tag::Width | Tag::Height
                if parent == Some(Tag::Material) =>
            {
                self.end_material_field(tag, at)
            }
            Tag::IncidentDataStructure => self.end_layout(at),
            Tag::AngleBasisName | Tag::NPhis | Tag::LowerTheta | Tag::UpperTheta | Tag::AngleBasisBlock | Tag::AngleBasis => {
                self.end_basis_part(tag, at, parent)
            }
            Tag::Wavelength
            | Tag::WavelengthDataDirection
            | Tag::ColumnAngleBasis
            | Tag::RowAngleBasis
            | Tag::WavelengthDataBlock
            | Tag::WavelengthData => self.end_data_part(tag, at, parent),
            _ => Ok(()),
        }
    }

    /// Name, Manufacturer, DeviceType and the lengths (in metres) of the Material.
    fn end_material_field(&mut self, tag: Tag, at: usize) -> Result<(), Error> {
        let t = self.take_text();
        match tag {
            Tag::Name => self.material.name = t,
            Tag::Manufacturer => self.material.manufacturer = t,
            Tag::DeviceType => self.material.device_type = t,
            _ => {
                let unit = self.unit.take();
                let v = if t.is_empty() { None } else { Some(self.length(tag, &t, at, unit)?) };
                match tag {
                    Tag::Thickness => self.material.thickness = v,
                    Tag::Width => self.material.width = v,
                    _ => self.material.height = v,
                }
            }
        }
        Ok(())
    }

    /// A Thickness, Width or Height in metres, from its text and `unit` attribute.
    fn length(&self, tag: Tag, t: &str, at: usize, unit: Option<(String, usize)>) -> Result<f64, Error> {
        let what = match tag {
            Tag::Thickness => "Thickness",
            Tag::Width => "Width",
            _ => "Height",
        };
        let v = self.number(t, at, what)?;
        let scale = match &unit {
            None => 1.0,
            Some((u, uat)) => unit_scale(u).ok_or_else(|| {
                self.err(*uat, format!("unknown unit '{u}' (expected Meter, Centimeter, Millimeter, Foot or Inch)"))
            })?,
        };
        Ok(v * scale)
    }

    fn end_layout(&mut self, at: usize) -> Result<(), Error> {
        let t = self.take_text();
        self.layout = Some(match t.as_str() {
            "Columns" => Layout::Columns,
            "Rows" => Layout::Rows,
            s if s.starts_with("TensorTree") => {
                return Err(Error::unsupported(
                    self.file,
                    format!("tensor-tree BSDF (IncidentDataStructure {s}): only matrix BSDFs (Columns/Rows) are supported"),
                ));
            }
            s => {
                return Err(self.err(at, format!("IncidentDataStructure '{s}': expected Columns or Rows (or TensorTree3/4)")));
            }
        });
        Ok(())
    }

    /// The parts of an AngleBasis definition; the whole basis is checked at its end.
    fn end_basis_part(&mut self, tag: Tag, at: usize, parent: Option<Tag>) -> Result<(), Error> {
        match tag {
            Tag::AngleBasisName if parent == Some(Tag::AngleBasis) => {
                let t = self.take_text();
                if let Some(b) = self.basis.as_mut() {
                    b.name = Some(t);
                }
            }
            Tag::NPhis | Tag::LowerTheta | Tag::UpperTheta if self.block.is_some() => {
                let t = self.take_text();
                if tag == Tag::NPhis {
                    let n: usize = t.parse().map_err(|_| self.err(at, format!("nPhis: '{t}' is not a count")))?;
                    self.block.as_mut().unwrap().nphis = Some((n, at));
                } else {
                    let v = self.number(&t, at, if tag == Tag::LowerTheta { "LowerTheta" } else { "UpperTheta" })?;
                    let b = self.block.as_mut().unwrap();
                    if tag == Tag::LowerTheta { b.lower = Some((v, at)) } else { b.upper = Some((v, at)) }
                }
            }
            Tag::AngleBasisBlock => {
                let Some(blk) = self.block.take() else {
                    return Err(self.err(at, "unbalanced AngleBasisBlock"));
                };
                if blk.nphis.is_none() || blk.lower.is_none() || blk.upper.is_none() {
                    return Err(self.err(blk.at, "AngleBasisBlock needs nPhis and ThetaBounds (LowerTheta, UpperTheta)"));
                }
                let Some(b) = self.basis.as_mut() else {
                    return Err(self.err(at, "AngleBasisBlock outside an AngleBasis"));
                };
                b.blocks.push(blk);
            }
            Tag::AngleBasis if parent == Some(Tag::DataDefinition) => {
                let Some(pb) = self.basis.take() else {
                    return Err(self.err(at, "unbalanced AngleBasis"));
                };
                self.finish_basis(pb)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// The parts of a WavelengthData; the whole block is checked at its end.
    fn end_data_part(&mut self, tag: Tag, at: usize, parent: Option<Tag>) -> Result<(), Error> {
        match tag {
            Tag::Wavelength if parent == Some(Tag::WavelengthData) => {
                let t = self.take_text();
                self.wavelength = Some(Wavelength::parse(&t));
            }
            Tag::WavelengthDataDirection if self.wdb.is_some() => {
                let t = self.take_text();
                let d = Direction::parse(&t).ok_or_else(|| {
                    self.err(
                        at,
                        format!(
                            "WavelengthDataDirection '{t}': expected Transmission Front, Transmission Back, Reflection Front or Reflection Back"
                        ),
                    )
                })?;
                self.wdb.as_mut().unwrap().direction = Some(d);
            }
            Tag::ColumnAngleBasis | Tag::RowAngleBasis if self.wdb.is_some() => {
                let t = self.take_text();
                let b = self.wdb.as_mut().unwrap();
                if tag == Tag::ColumnAngleBasis { b.cols = Some((t, at)) } else { b.rows = Some((t, at)) }
            }
            Tag::WavelengthDataBlock => {
                let Some(b) = self.wdb.take() else {
                    return Err(self.err(at, "unbalanced WavelengthDataBlock"));
                };
                self.finish_block(b)?;
            }
            Tag::WavelengthData => self.wavelength = None,
            _ => {}
        }
        Ok(())
    }

    fn finish_basis(&mut self, pb: PendingBasis) -> Result<(), Error> {
        let Some(name) = pb.name.filter(|n| !n.is_empty()) else {
            return Err(self.err(pb.at, "AngleBasis without an AngleBasisName"));
        };
        if pb.blocks.is_empty() {
            return Err(self.err(pb.at, format!("AngleBasis '{name}' has no AngleBasisBlock")));
        }
        let mut defs = Vec::with_capacity(pb.blocks.len() + 1);
        let mut prev_upper: Option<f64> = None;
        for (k, b) in pb.blocks.iter().enumerate() {
            let (n, nat) = b.nphis.unwrap();
            let (lo, loat) = b.lower.unwrap();
            let (hi, hiat) = b.upper.unwrap();
            match prev_upper {
                None if lo != 0.0 => {
                    return Err(
                        self.err(loat, format!("AngleBasis '{name}': the first block must start at LowerTheta 0, not {lo}"))
                    );
                }
                Some(p) if (lo - p).abs() > 1e-6 => {
                    let kind = if lo > p { "a gap" } else { "an overlap" };
                    return Err(self.err(
                        loat,
                        format!("AngleBasis '{name}', block {}: LowerTheta {lo} does not meet the previous UpperTheta {p} ({kind} between bands)", k + 1),
                    ));
                }
                _ => {}
            }
            if hi <= lo {
                return Err(
                    self.err(hiat, format!("AngleBasis '{name}', block {}: UpperTheta {hi} is not above LowerTheta {lo}", k + 1))
                );
            }
            if (k == 0) != (n == 1) {
                let what = if k == 0 {
                    "the first block (the cap) must have nPhis 1"
                } else {
                    "only the first block (the cap) may have nPhis 1"
                };
                return Err(self.err(nat, format!("AngleBasis '{name}', block {}: {what}, found {n}", k + 1)));
            }
            // Use the previous upper bound so that rounding in the file cannot open a gap.
            defs.push((prev_upper.unwrap_or(0.0), n));
            prev_upper = Some(hi);
        }
        let last = prev_upper.unwrap();
        if (last - 90.0).abs() > 1e-6 {
            let at = pb.blocks.last().unwrap().upper.unwrap().1;
            return Err(self.err(at, format!("AngleBasis '{name}': the last block must end at UpperTheta 90, not {last}")));
        }
        defs.push((90.0, 0));
        let basis = Basis::new(&name, &defs).map_err(|e| self.err(pb.at, e.to_string()))?;
        self.registry.register(basis).map_err(|e| self.err(pb.at, e.to_string()))?;
        Ok(())
    }

    fn finish_block(&mut self, b: PendingBlock) -> Result<(), Error> {
        let Some(Some(wavelength)) = self.wavelength else {
            return Ok(()); // Solar, NIR, ...: Radiance skips them too.
        };
        let Some(direction) = b.direction else {
            return Err(self.err(b.at, "WavelengthDataBlock without a WavelengthDataDirection"));
        };
        let basis = |p: &Parser, which: &str, v: &Option<(String, usize)>| -> Result<Arc<Basis>, Error> {
            let Some((name, at)) = v else {
                return Err(p.err(b.at, format!("WavelengthDataBlock without a {which}")));
            };
            p.registry.get(name).ok_or_else(|| {
                let known: Vec<&str> = p.registry.names().collect();
                p.err(
                    *at,
                    format!(
                        "unknown angle basis '{name}' (known: {}; other bases must be defined in an AngleBasis block)",
                        known.join(", ")
                    ),
                )
            })
        };
        let cols = basis(self, "ColumnAngleBasis", &b.cols)?;
        let rows = basis(self, "RowAngleBasis", &b.rows)?;
        let Some(data_at) = b.data_at else {
            return Err(self.err(b.at, "WavelengthDataBlock without ScatteringData"));
        };
        let (ninc, nout) = (cols.len(), rows.len());
        let n = ninc * nout;
        if b.values.len() != n {
            let what = format!(
                "ScatteringData has {} values, expected {n} ({nout} rows ({}) x {ninc} columns ({}))",
                b.values.len(),
                rows.name(),
                cols.name()
            );
            return Err(self.err(b.first_extra.unwrap_or(data_at), what));
        }
        if self.components.iter().any(|c| c.direction == direction && c.wavelength == wavelength) {
            return Err(self.err(b.at, format!("a second '{}' block for {}", direction.as_str(), wavelength.as_str())));
        }
        let data = match self.layout {
            Some(Layout::Rows) => {
                // Rows: ninc lines of nout values, the transpose of our layout.
                let mut d = vec![0.0; n];
                for i in 0..ninc {
                    for o in 0..nout {
                        d[o * ninc + i] = b.values[i * nout + o];
                    }
                }
                d
            }
            _ => b.values,
        };
        self.components.push(Component { direction, wavelength, matrix: Matrix { cols, rows, data } });
        Ok(())
    }
}

fn is_sep(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\n' | b'\r' | b',')
}

fn unit_scale(u: &str) -> Option<f64> {
    Some(match u.to_ascii_lowercase().as_str() {
        "meter" | "meters" | "metre" | "m" => 1.0,
        "centimeter" | "centimeters" | "cm" => 0.01,
        "millimeter" | "millimeters" | "mm" => 0.001,
        "foot" | "feet" | "ft" => 0.3048,
        "inch" | "inches" | "in" => 0.0254,
        _ => return None,
    })
}

