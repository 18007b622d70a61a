//! Reading Radiance scene text (primitives, comments, `!command` lines) and writing
//! primitives back in the layout upstream mkillum uses.

use super::Error;
use std::fmt::Write as _;

/// A primitive: `modifier type identifier`, then strings, integers and reals.
#[derive(Debug, Clone, PartialEq)]
pub struct Prim {
    pub modifier: String,
    pub ptype: String,
    pub name: String,
    pub sargs: Vec<String>,
    /// Kept as text (upstream prints them as read).
    pub iargs: Vec<String>,
    pub rargs: Vec<f64>,
    /// Where it was read, for messages.
    pub origin: String,
}

/// One element of the input, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A comment line (without the line end, leading white space removed).
    Comment(String),
    /// A `#@mkillum` line: the text after `#@mkillum`, and where it was.
    Options {
        rest: String,
        origin: String,
    },
    Prim(Prim),
}

/// Runs an inline `!command` and returns its output (the scene text it generates).
pub type CommandRunner<'a> = dyn Fn(&str) -> Result<String, String> + 'a;

/// Reads scene text. `name` is how messages name the source (upstream says
/// "(standard input)" for stdin).
pub fn read(text: &str, name: &str, run: &CommandRunner, out: &mut Vec<Item>) -> Result<(), Error> {
    read_nested(text, name, run, out, 0)
}

/// `!command` output that runs `!command` again would recurse without end.
const MAX_COMMAND_DEPTH: usize = 16;

fn read_nested(text: &str, name: &str, run: &CommandRunner, out: &mut Vec<Item>, depth: usize) -> Result<(), Error> {
    let mut r = Reader {
        text: text.as_bytes(),
        pos: 0,
        line: 1,
        name,
    };
    loop {
        r.skip_ws();
        let Some(c) = r.peek() else { return Ok(()) };
        let origin = format!("{name}, line {}", r.line);
        match c {
            b'#' => out.push(comment(&r.rest_of_line(), origin)),
            b'!' => {
                let cmd = command_line(&mut r);
                if depth >= MAX_COMMAND_DEPTH {
                    return Err(Error::Input {
                        origin,
                        what: format!("'!{cmd}': commands nested more than {MAX_COMMAND_DEPTH} deep (does its output run itself?)"),
                    });
                }
                let text = run(&cmd).map_err(|what| Error::Input { origin, what })?;
                read_nested(&text, &format!("command '{cmd}'"), run, out, depth + 1)?;
            }
            _ => out.push(Item::Prim(primitive(&mut r, origin)?)),
        }
    }
}

/// A comment line: a `#@mkillum` options line, or any other comment.
fn comment(l: &str, origin: String) -> Item {
    let l = l.trim_end_matches('\r');
    match l.strip_prefix("#@mkillum") {
        Some(rest) if rest.is_empty() || rest.starts_with([' ', '\t']) => Item::Options {
            rest: rest.to_string(),
            origin,
        },
        _ => Item::Comment(l.to_string()),
    }
}

/// A `!command` line (continued on the next line after a trailing '\\'), without the '!'.
fn command_line(r: &mut Reader) -> String {
    let mut cmd = r.rest_of_line();
    while cmd.ends_with('\\') {
        cmd.pop();
        cmd.push('\n');
        cmd.push_str(&r.rest_of_line());
    }
    cmd[1..].trim().to_string()
}

/// A primitive starting at `origin`: `modifier type identifier`, then its arguments (an
/// alias has its target only).
fn primitive(r: &mut Reader, origin: String) -> Result<Prim, Error> {
    let bad = |what: String| Error::Input {
        origin: origin.clone(),
        what,
    };
    let modifier = r.word().ok_or_else(|| bad("expected a modifier".into()))?;
    let ptype = r
        .word()
        .ok_or_else(|| bad(format!("'{modifier}': expected a primitive type")))?;
    let name = r
        .word()
        .ok_or_else(|| bad(format!("'{modifier} {ptype}': expected an identifier")))?;
    let what = format!("{ptype} '{name}'");
    // `mod alias name reference`: no argument counts.
    if ptype == "alias" {
        let target = r
            .word()
            .ok_or_else(|| bad(format!("{what}: expected the name it stands for")))?;
        return Ok(Prim { modifier, ptype, name, sargs: vec![target], iargs: Vec::new(), rargs: Vec::new(), origin });
    }
    let ns = count(r, &origin, &what, "string")?;
    // The count is the file's word: allocate as arguments arrive, not all up front.
    let mut sargs = Vec::with_capacity(ns.min(64));
    for k in 0..ns {
        sargs.push(r.word().ok_or_else(|| {
            bad(format!("{what}: string argument {} of {ns} missing", k + 1))
        })?);
    }
    let ni = count(r, &origin, &what, "integer")?;
    let mut iargs = Vec::with_capacity(ni.min(64));
    for k in 0..ni {
        let w = r.word().ok_or_else(|| {
            bad(format!(
                "{what}: integer argument {} of {ni} missing",
                k + 1
            ))
        })?;
        if w.parse::<i64>().is_err() {
            return Err(bad(format!("{what}: integer argument {} is '{w}'", k + 1)));
        }
        iargs.push(w);
    }
    let nr = count(r, &origin, &what, "real")?;
    let mut rargs = Vec::with_capacity(nr.min(4096));
    for k in 0..nr {
        let w = r
            .word()
            .ok_or_else(|| bad(format!("{what}: real argument {} of {nr} missing", k + 1)))?;
        let v = parse_real(&w).ok_or_else(|| {
            bad(format!(
                "{what}: real argument {} is '{w}', not a number",
                k + 1
            ))
        })?;
        rargs.push(v);
    }
    Ok(Prim { modifier, ptype, name, sargs, iargs, rargs, origin })
}

/// The number of `kind` arguments of primitive `what`.
fn count(r: &mut Reader, origin: &str, what: &str, kind: &str) -> Result<usize, Error> {
    let w = r.word().ok_or_else(|| Error::Input {
        origin: origin.to_string(),
        what: format!(
            "{what}: expected the number of {kind} arguments, found the end of the input"
        ),
    })?;
    w.parse::<usize>().map_err(|_| Error::Input {
        origin: origin.to_string(),
        what: format!("{what}: expected the number of {kind} arguments, found '{w}'"),
    })
}

fn parse_real(w: &str) -> Option<f64> {
    let v: f64 = w.parse().ok()?;
    v.is_finite().then_some(v)
}

struct Reader<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
    #[allow(dead_code)]
    name: &'a str,
}

impl Reader<'_> {
    fn peek(&self) -> Option<u8> {
        self.text.get(self.pos).copied()
    }
    fn skip_ws(&mut self) {
        while let Some(c) = self.peek() {
            if !c.is_ascii_whitespace() {
                break;
            }
            if c == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }
    fn word(&mut self) -> Option<String> {
        self.skip_ws();
        let start = self.pos;
        while let Some(c) = self.peek() {
            if c.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        (self.pos > start)
            .then(|| String::from_utf8_lossy(&self.text[start..self.pos]).into_owned())
    }
    fn rest_of_line(&mut self) -> String {
        let start = self.pos;
        while let Some(c) = self.peek() {
            if c == b'\n' {
                break;
            }
            self.pos += 1;
        }
        let s = String::from_utf8_lossy(&self.text[start..self.pos]).into_owned();
        if self.peek() == Some(b'\n') {
            self.pos += 1;
            self.line += 1;
        }
        s
    }
}

/// C's `%.{prec}g`.
pub fn fmt_g(v: f64, prec: usize) -> String {
    if v == 0.0 {
        return if v.is_sign_negative() {
            "-0".into()
        } else {
            "0".into()
        };
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let p = prec.max(1);
    let e = format!("{:.*e}", p - 1, v);
    let (mant, exp) = e.split_once('e').expect("exponent");
    let exp: i32 = exp.parse().expect("exponent digits");
    if exp < -4 || exp >= p as i32 {
        let mant = strip_zeros(mant);
        format!("{mant}e{}{:02}", if exp < 0 { '-' } else { '+' }, exp.abs())
    } else {
        let decimals = (p as i32 - 1 - exp).max(0) as usize;
        strip_zeros(&format!("{:.*}", decimals, v)).to_string()
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// C's `%e` (6 decimals, at least two exponent digits).
pub fn fmt_e(v: f64) -> String {
    let e = format!("{:.6e}", v);
    let (mant, exp) = e.split_once('e').expect("exponent");
    let exp: i32 = exp.parse().expect("exponent digits");
    format!("{mant}e{}{:02}", if exp < 0 { '-' } else { '+' }, exp.abs())
}

/// A primitive in upstream's layout: a blank line, the header line, strings on one line,
/// integers on one line, reals three to a line.
pub fn write_prim(p: &Prim, out: &mut String) {
    if p.ptype == "alias" {
        let _ = writeln!(out, "\n{} alias {} {}", p.modifier, p.name, p.sargs.join(" "));
        return;
    }
    let _ = write!(out, "\n{} {} {}\n", p.modifier, p.ptype, p.name);
    out.push_str(&p.sargs.len().to_string());
    for s in &p.sargs {
        out.push(' ');
        out.push_str(s);
    }
    out.push('\n');
    out.push_str(&p.iargs.len().to_string());
    for s in &p.iargs {
        out.push(' ');
        out.push_str(s);
    }
    out.push('\n');
    out.push_str(&p.rargs.len().to_string());
    out.push('\n');
    for (k, v) in p.rargs.iter().enumerate() {
        let _ = write!(out, " {:>18}", fmt_g(*v, 12));
        if k % 3 == 2 || k + 1 == p.rargs.len() {
            out.push('\n');
        }
    }
}

/// A primitive as scene text that any Radiance reader accepts (for handing to upstream).
pub fn prim_text(p: &Prim) -> String {
    let mut s = String::new();
    write_prim(p, &mut s);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_format_like_c() {
        for (v, want) in [
            (1.0, "1"),
            (0.001, "0.001"),
            (0.123456789012345, "0.123456789012"),
            (123456789.123, "123456789.123"),
            (1e20, "1e+20"),
            (-0.0, "-0"),
            (0.5, "0.5"),
            (1e-5, "1e-05"),
            (123456789012345.0, "1.23456789012e+14"),
            (2.7, "2.7"),
        ] {
            assert_eq!(fmt_g(v, 12), want, "{v}");
        }
        assert_eq!(fmt_e(1.0), "1.000000e+00");
        assert_eq!(fmt_e(-7.586207e-01), "-7.586207e-01");
        assert_eq!(fmt_e(0.0), "0.000000e+00");
    }

    #[test]
    fn reads_and_writes() {
        let text = "# c\nvoid plastic p 0 0 5 1e-3 0.123456789012345 123456789.123 -0 1e20\n#@mkillum d=4\n!gen\n";
        let run = |cmd: &str| -> Result<String, String> {
            assert_eq!(cmd, "gen");
            Ok("p sphere s 0 0 4 1 2 3 .5\n".into())
        };
        let mut items = Vec::new();
        read(text, "t.rad", &run, &mut items).unwrap();
        assert_eq!(items.len(), 4);
        let Item::Prim(p) = &items[1] else { panic!() };
        let mut s = String::new();
        write_prim(p, &mut s);
        assert_eq!(
            s,
            "\nvoid plastic p\n0\n0\n5\n              0.001     0.123456789012      123456789.123\n                 -0              1e+20\n"
        );
        assert!(matches!(&items[2], Item::Options { rest, .. } if rest == " d=4"));
        assert!(
            matches!(&items[3], Item::Prim(p) if p.ptype == "sphere" && p.origin.starts_with("command"))
        );
    }

    #[test]
    fn bad_input_names_the_line() {
        let run = |_: &str| -> Result<String, String> { Err("no".into()) };
        let mut items = Vec::new();
        let e = read(
            "void polygon w\n0\n0\n12 1 2 x\n",
            "w.rad",
            &run,
            &mut items,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("w.rad, line 1") && e.contains("'x'"), "{e}");
        let e = read("void polygon w 0 0 12 1 2 3\n", "w.rad", &run, &mut items)
            .unwrap_err()
            .to_string();
        assert!(e.contains("real argument 4 of 12 missing"), "{e}");
    }
}
