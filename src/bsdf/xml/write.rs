//! The writer: validation, then the XML as stock Radiance reads it.

use super::WriteOptions;
use crate::basis::{Basis, KLEMS_FULL, KLEMS_HALF, KLEMS_QUARTER, Registry};
use crate::bsdf::{BsdfFile, Direction, Error, Wavelength};
use std::collections::HashMap;
use std::io::{self, Write};

pub(super) fn check_writable(file: &BsdfFile, name: &str) -> Result<(), Error> {
    let invalid = |what: String| Error::invalid(name, what);
    if file.components.is_empty() {
        return Err(invalid("nothing to write: no components".into()));
    }
    let mut seen: HashMap<&str, &Basis> = HashMap::new();
    let builtin = Registry::klems_only();
    for (k, c) in file.components.iter().enumerate() {
        let m = &c.matrix;
        if m.data.len() != m.ninc() * m.nout() {
            return Err(invalid(format!(
                "component {k} ({}): {} values for {} x {} patches",
                c.direction.as_str(),
                m.data.len(),
                m.nout(),
                m.ninc()
            )));
        }
        if let Some(p) = m.data.iter().position(|v| !(*v as f32).is_finite()) {
            return Err(invalid(format!(
                "component {k} ({}): value {} at row {}, column {} is not a finite float",
                c.direction.as_str(),
                m.data[p],
                p / m.ninc(),
                p % m.ninc()
            )));
        }
        if file.components[..k].iter().any(|o| o.direction == c.direction && o.wavelength == c.wavelength) {
            return Err(invalid(format!("two components for {} / {}", c.direction.as_str(), c.wavelength.as_str())));
        }
        for b in [&m.cols, &m.rows] {
            if let Some(known) = seen.get(b.name())
                && !known.same_definition(b)
            {
                return Err(invalid(format!("two different bases named '{}':\n  {known}\n  {b}", b.name())));
            }
            if let Some(k) = builtin.get(b.name())
                && !k.same_definition(b)
            {
                return Err(invalid(format!(
                    "basis '{}' differs from Radiance's built-in one, which Radiance would use instead:\n  built in: {k}\n  this one: {b}",
                    b.name()
                )));
            }
            seen.insert(b.name(), b);
        }
    }
    Ok(())
}

fn esc(s: &str) -> std::borrow::Cow<'_, str> {
    quick_xml::escape::escape(s)
}

/// Shortest decimal that reads back as the same f32; exponent form outside [1e-4, 1e7)
/// keeps tiny and huge values short.
fn write_value(w: &mut dyn Write, v: f64) -> io::Result<()> {
    let f = v as f32;
    let a = f.abs();
    if f == 0.0 {
        w.write_all(b"0")
    } else if (1e-4..1e7).contains(&a) {
        write!(w, "{f}")
    } else {
        write!(w, "{f:e}")
    }
}

fn fmt_length(v: f64) -> String {
    format!("{v}")
}

fn is_builtin(name: &str) -> bool {
    [KLEMS_FULL, KLEMS_HALF, KLEMS_QUARTER].contains(&name)
}

pub(super) fn emit(w: &mut dyn Write, file: &BsdfFile, opts: &WriteOptions) -> io::Result<()> {
    let m = &file.material;
    writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#)?;
    writeln!(
        w,
        r#"<WindowElement xmlns="http://windows.lbl.gov" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:schemaLocation="http://windows.lbl.gov/BSDF-v1.4.xsd">"#
    )?;
    writeln!(w, "<!-- Written by cfsrad {} -->", env!("CARGO_PKG_VERSION"))?;
    writeln!(w, "<WindowElementType>System</WindowElementType>")?;
    writeln!(w, "<FileType>BSDF</FileType>")?;
    writeln!(w, "<Optical>\n<Layer>\n\t<Material>")?;
    writeln!(w, "\t\t<Name>{}</Name>", esc(&m.name))?;
    writeln!(w, "\t\t<Manufacturer>{}</Manufacturer>", esc(&m.manufacturer))?;
    if let Some(t) = m.thickness {
        writeln!(w, "\t\t<Thickness unit=\"Meter\">{}</Thickness>", fmt_length(t))?;
    }
    let dt = if m.device_type.is_empty() { "Other" } else { m.device_type.as_str() };
    writeln!(w, "\t\t<DeviceType>{}</DeviceType>", esc(dt))?;
    if let Some(v) = m.width {
        writeln!(w, "\t\t<Width unit=\"Meter\">{}</Width>", fmt_length(v))?;
    }
    if let Some(v) = m.height {
        writeln!(w, "\t\t<Height unit=\"Meter\">{}</Height>", fmt_length(v))?;
    }
    writeln!(w, "\t</Material>")?;
    writeln!(w, "\t<DataDefinition>\n\t\t<IncidentDataStructure>Columns</IncidentDataStructure>")?;
    let mut defined: Vec<&str> = Vec::new();
    if !opts.legacy {
        for c in &file.components {
            for b in [&c.matrix.cols, &c.matrix.rows] {
                if is_builtin(b.name()) || defined.contains(&b.name()) {
                    continue;
                }
                defined.push(b.name());
                write_basis(w, b)?;
            }
        }
    }
    writeln!(w, "\t</DataDefinition>")?;
    for c in &file.components {
        let (detector, sdt) = (
            match c.wavelength {
                Wavelength::Visible => "ASTM E308 1931 Y.dsp",
                Wavelength::CieX => "ASTM E308 1931 X.dsp",
                Wavelength::CieZ => "ASTM E308 1931 Z.dsp",
            },
            match c.direction {
                Direction::TransmissionFront | Direction::TransmissionBack => "BTDF",
                _ => "BRDF",
            },
        );
        writeln!(w, "\t<WavelengthData>\n\t\t<LayerNumber>System</LayerNumber>")?;
        writeln!(w, "\t\t<Wavelength unit=\"Integral\">{}</Wavelength>", c.wavelength.as_str())?;
        writeln!(w, "\t\t<SourceSpectrum>CIE Illuminant D65 1nm.ssp</SourceSpectrum>")?;
        writeln!(w, "\t\t<DetectorSpectrum>{detector}</DetectorSpectrum>")?;
        writeln!(w, "\t\t<WavelengthDataBlock>")?;
        writeln!(w, "\t\t\t<WavelengthDataDirection>{}</WavelengthDataDirection>", c.direction.as_str())?;
        writeln!(w, "\t\t\t<ColumnAngleBasis>{}</ColumnAngleBasis>", esc(c.matrix.cols.name()))?;
        writeln!(w, "\t\t\t<RowAngleBasis>{}</RowAngleBasis>", esc(c.matrix.rows.name()))?;
        writeln!(w, "\t\t\t<ScatteringDataType>{sdt}</ScatteringDataType>")?;
        writeln!(w, "\t\t\t<ScatteringData>")?;
        let ninc = c.matrix.ninc();
        for row in c.matrix.data.chunks(ninc.max(1)) {
            for (i, &v) in row.iter().enumerate() {
                if i > 0 {
                    w.write_all(b" ")?;
                }
                write_value(w, v)?;
            }
            w.write_all(b"\n")?;
        }
        writeln!(w, "\t\t\t</ScatteringData>\n\t\t</WavelengthDataBlock>\n\t</WavelengthData>")?;
    }
    writeln!(w, "</Layer>\n</Optical>\n</WindowElement>")?;
    Ok(())
}

fn write_basis(w: &mut dyn Write, b: &Basis) -> io::Result<()> {
    writeln!(w, "\t\t<AngleBasis>\n\t\t\t<AngleBasisName>{}</AngleBasisName>", esc(b.name()))?;
    for (k, band) in b.bands().iter().enumerate() {
        let theta = if k == 0 { 0.0 } else { 0.5 * (band.tmin + band.tmax) };
        writeln!(w, "\t\t\t<AngleBasisBlock>")?;
        writeln!(w, "\t\t\t\t<Theta>{theta}</Theta>\n\t\t\t\t<nPhis>{}</nPhis>", band.nphis)?;
        writeln!(
            w,
            "\t\t\t\t<ThetaBounds>\n\t\t\t\t\t<LowerTheta>{}</LowerTheta>\n\t\t\t\t\t<UpperTheta>{}</UpperTheta>\n\t\t\t\t</ThetaBounds>",
            band.tmin, band.tmax
        )?;
        writeln!(w, "\t\t\t</AngleBasisBlock>")?;
    }
    writeln!(w, "\t\t</AngleBasis>")
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_repr_round_trips_as_f32() {
        for v in [0.0, 1.0, 0.1, 1.0 / 3.0, 1e-30, 123456789.0, -2.5e-5, 3.4e38, 1.17e-38, 0.15915494309189535] {
            let mut out = Vec::new();
            write_value(&mut out, v).unwrap();
            let s = String::from_utf8(out).unwrap();
            assert_eq!(s.parse::<f32>().unwrap(), v as f32, "{v} -> {s}");
            assert!(s.len() <= 14, "{s}");
        }
    }
}
