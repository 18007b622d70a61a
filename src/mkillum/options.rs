//! The command line and the `#@mkillum` variables, as upstream mkillum reads them, plus the
//! BSDF variables upstream dropped in 2012 (`d=file.xml`, `u=`, `t=`).

use std::path::PathBuf;

/// The command line: `mkillum [-n N] [rtrace options] octree [< file ..]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MkillumArgs {
    /// `-n`: rtrace processes.
    pub nproc: usize,
    /// Everything for rtrace, verbatim and in order.
    pub rtrace_opts: Vec<String>,
    pub octree: PathBuf,
    /// Input files (after `<`); empty means standard input.
    pub inputs: Vec<PathBuf>,
    /// The arguments as given (without the program name), for the output header and for
    /// handing the run to upstream.
    pub argv: Vec<String>,
}

/// What the command line asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Invocation {
    Run(MkillumArgs),
    /// `-defaults`, or a command line we leave to upstream to judge (its messages).
    Upstream(Vec<String>),
}

/// Splits the command line the way upstream does. Anything unusual (no octree, `-defaults`)
/// goes to upstream unchanged, so that its messages and exit codes are the ones users see.
pub fn parse_command_line(argv: &[String]) -> Invocation {
    if argv.iter().any(|a| a == "-defaults") {
        return Invocation::Upstream(argv.to_vec());
    }
    let mut nproc = 1;
    let mut rest: Vec<String> = Vec::new();
    let mut i = 0;
    while i < argv.len() {
        if argv[i] == "-n" && i + 1 < argv.len() {
            match argv[i + 1].parse::<usize>() {
                Ok(n) if n >= 1 => nproc = n,
                _ => return Invocation::Upstream(argv.to_vec()),
            }
            i += 2;
            continue;
        }
        rest.push(argv[i].clone());
        i += 1;
    }
    let (before, inputs) = match rest.iter().position(|a| a == "<") {
        Some(p) => (
            rest[..p].to_vec(),
            rest[p + 1..].iter().map(PathBuf::from).collect(),
        ),
        None => (rest.clone(), Vec::new()),
    };
    let Some((octree, opts)) = before.split_last() else {
        return Invocation::Upstream(argv.to_vec());
    };
    if octree.starts_with('-') {
        return Invocation::Upstream(argv.to_vec());
    }
    Invocation::Run(MkillumArgs {
        nproc,
        rtrace_opts: opts.to_vec(),
        octree: PathBuf::from(octree),
        inputs,
        argv: argv.to_vec(),
    })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colour {
    /// `c=d`: a distribution per channel.
    Distribution,
    /// `c=a`: average colour, grey distribution.
    Average,
    /// `c=n`: grey.
    None,
}

impl Colour {
    pub fn letter(self) -> char {
        match self {
            Colour::Distribution => 'd',
            Colour::Average => 'a',
            Colour::None => 'n',
        }
    }
}

/// Which surfaces become secondary sources.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Select {
    /// `a`
    All,
    /// `i=mod`
    Include(String),
    /// `e=mod`
    Exclude(String),
    /// `n`: none (void surfaces are dropped).
    None,
}

impl Select {
    pub fn selects(&self, modifier: &str) -> bool {
        match self {
            Select::All => true,
            Select::Include(m) => m == modifier,
            Select::Exclude(m) => m != modifier,
            Select::None => false,
        }
    }
}

/// A world axis with a sign (`u=`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Up {
    pub axis: usize,
    pub sign: f64,
}

impl Up {
    pub fn vector(self) -> [f64; 3] {
        let mut v = [0.0; 3];
        v[self.axis] = self.sign;
        v
    }
    pub fn show(self) -> String {
        format!(
            "{}{}",
            if self.sign < 0.0 { '-' } else { '+' },
            ['X', 'Y', 'Z'][self.axis]
        )
    }
}

/// The state the `#@mkillum` lines change.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// `o=`
    pub output: Option<String>,
    /// `m=`
    pub material: String,
    /// Base of data file names (`f=`, or `m=` while no `f=` was given).
    pub data_base: String,
    /// `f=` given: data files are numbered from the base and overwritten.
    pub data_explicit: bool,
    pub select: Select,
    /// `b=`
    pub min_bright: f64,
    /// `c=`
    pub colour: Colour,
    /// `d=` integer: direction samples per projected steradian (upstream's own mode).
    pub density: i64,
    /// `d=file.xml`
    pub bsdf: Option<String>,
    /// Where `d=file.xml` was set (for messages).
    pub bsdf_origin: String,
    /// `s=`
    pub samples: i64,
    /// `l+`
    pub light: bool,
    /// `u=`
    pub up: Up,
    /// `t=`
    pub thickness: f64,
    /// cfsrad's `x=i`: spread a distant source (the sun) over the incident patches around its
    /// direction (bilinear between patch centres) instead of all into the patch that holds it.
    /// `x=p` (default): patch-constant, as the matrix is.
    pub interpolate: bool,
    /// cfsrad's `w=`: which transmission block of the BSDF file drives the output.
    pub block: Block,
    /// cfsrad's `r=`: the form of the BSDF output (docs/mkillum-output.md).
    pub output_form: OutputForm,
    /// cfsrad's `k=`: how the room side reflects the file's `Reflection Back` (docs/mkillum.md).
    pub reflect: Reflect,
}

/// `k=r` (default): a reflecting layer in front of the output (the renderer computes the
/// reflection, each point its own); `k=e`: the emitter carries it, ρE/π added to every
/// direction, E the room's light on the surface measured in mkillum's octree (run on an
/// octree that holds the previous output: the same render cost as no reflection); `k=n`:
/// none (the room side is black).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reflect {
    #[default]
    Layer,
    Emitter,
    None,
}

/// `w=a` (default): `Transmission Front` when the file has it, else `Transmission Back`
/// through reciprocity; `w=f`: the front block only; `w=b`: the back block through
/// reciprocity, as upstream's BSDF material uses it for light entering the room.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Block {
    #[default]
    Auto,
    Front,
    Back,
}

/// `r=p`: one polygon with a patch-constant distribution (the renderer samples it at most 64
/// times); `r=c`: the same polygon whose distribution returns the mean over the renderer's
/// sample partition (parallelograms; other shapes get `r=p`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputForm {
    Plain,
    CellMean,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            output: None,
            material: "illum_mat".into(),
            data_base: "illum".into(),
            data_explicit: false,
            select: Select::All,
            min_bright: 0.0,
            colour: Colour::None,
            density: 48,
            bsdf: None,
            bsdf_origin: String::new(),
            samples: 32,
            light: false,
            up: Up { axis: 2, sign: 1.0 },
            thickness: 0.0,
            interpolate: false,
            block: Block::Auto,
            output_form: OutputForm::Plain,
            reflect: Reflect::Layer,
        }
    }
}

/// What one option line did.
#[derive(Debug, Default, PartialEq)]
pub struct LineOutcome {
    /// Bad tokens (upstream reports their count).
    pub errors: usize,
    /// A new data-file base was set (the numbering restarts).
    pub renamed: bool,
    /// The messages for each bad token (ours; upstream only counts them).
    pub messages: Vec<String>,
}

/// An integer the way upstream accepts it for `d=` and `s=`.
pub fn is_integer(s: &str) -> bool {
    let t = s.strip_prefix(['+', '-']).unwrap_or(s);
    !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit())
}

/// Applies the variables of one `#@mkillum` line (the text after `#@mkillum`). Good
/// tokens take effect even when others on the line are bad, as upstream does.
pub fn apply_line(rest: &str, st: &mut Settings) -> LineOutcome {
    let mut out = LineOutcome::default();
    for tok in rest.split_whitespace() {
        if let Err(m) = apply_token(tok, st, &mut out) {
            out.errors += 1;
            out.messages.push(format!("'{tok}': {m}"));
        }
    }
    out
}

fn apply_token(tok: &str, st: &mut Settings, out: &mut LineOutcome) -> Result<(), String> {
    match tok {
        "a" => st.select = Select::All,
        "n" => st.select = Select::None,
        "l+" => st.light = true,
        "l-" => st.light = false,
        "!" => {}
        _ => {
            let Some((key, v)) = tok.split_once('=') else {
                return Err("unknown option (expected a, n, l+, l- or name=value)".into());
            };
            apply_variable(key, v, st, out)?;
        }
    }
    Ok(())
}

fn nonempty(v: &str, what: &str) -> Result<String, String> {
    if v.is_empty() {
        Err(format!("expected {what}"))
    } else {
        Ok(v.to_string())
    }
}

/// The value among `choices` that `v` names, else the message `expected`.
fn choice<T: Copy>(v: &str, choices: &[(&str, T)], expected: &str) -> Result<T, String> {
    choices.iter().find(|(k, _)| *k == v).map(|(_, t)| *t).ok_or_else(|| expected.to_string())
}

/// `key=v`.
fn apply_variable(key: &str, v: &str, st: &mut Settings, out: &mut LineOutcome) -> Result<(), String> {
    match key {
        "o" => st.output = Some(nonempty(v, "a file name")?),
        "m" => {
            st.material = nonempty(v, "a material name")?;
            if !st.data_explicit {
                st.data_base = st.material.clone();
                out.renamed = true;
            }
        }
        "f" => {
            st.data_base = nonempty(v, "a file name")?;
            st.data_explicit = true;
            out.renamed = true;
        }
        "i" => st.select = Select::Include(nonempty(v, "a modifier name")?),
        "e" => st.select = Select::Exclude(nonempty(v, "a modifier name")?),
        "b" => st.min_bright = v.parse::<f64>().ok().filter(|b| b.is_finite()).ok_or("expected a real number")?,
        "c" => {
            let c = [("d", Colour::Distribution), ("a", Colour::Average), ("n", Colour::None)];
            st.colour = choice(v, &c, "expected c=d, c=a or c=n")?;
        }
        "d" => {
            if v.is_empty() {
                return Err("expected an integer or a BSDF file name".into());
            }
            if is_integer(v) {
                st.density = v.parse().map_err(|_| "integer out of range")?;
                st.bsdf = None;
            } else {
                st.bsdf = Some(v.to_string());
            }
        }
        "s" => {
            if !is_integer(v) {
                return Err("expected an integer".into());
            }
            st.samples = v.parse().map_err(|_| "integer out of range")?;
        }
        "u" => st.up = parse_up(v).ok_or("expected [+|-]{X|Y|Z}")?,
        "t" => st.thickness = v.parse::<f64>().ok().filter(|t| t.is_finite() && *t >= 0.0).ok_or("expected a thickness >= 0")?,
        "x" => {
            let x = "expected x=i (interpolate the sun between patches) or x=p (patch-constant)";
            st.interpolate = choice(v, &[("i", true), ("p", false)], x)?;
        }
        "w" => {
            let w = "expected w=f (Transmission Front), w=b (Transmission Back, reversed) or w=a (front if present)";
            st.block = choice(v, &[("a", Block::Auto), ("f", Block::Front), ("b", Block::Back)], w)?;
        }
        "r" => {
            let r = "expected r=c (cell-mean output) or r=p (plain polygon)";
            st.output_form = choice(v, &[("c", OutputForm::CellMean), ("p", OutputForm::Plain)], r)?;
        }
        "k" => {
            let k = "expected k=r (a layer reflects the room's light as the file's Reflection Back says), k=e (the emitter carries that reflection, from the room's light in the octree) or k=n (no reflection)";
            st.reflect = choice(v, &[("r", Reflect::Layer), ("e", Reflect::Emitter), ("n", Reflect::None)], k)?;
        }
        _ => return Err("unknown variable".into()),
    }
    Ok(())
}

fn parse_up(v: &str) -> Option<Up> {
    let (sign, rest) = match v.as_bytes().first()? {
        b'+' => (1.0, &v[1..]),
        b'-' => (-1.0, &v[1..]),
        _ => (1.0, v),
    };
    let axis = match rest {
        "X" | "x" => 0,
        "Y" | "y" => 1,
        "Z" | "z" => 2,
        _ => return None,
    };
    Some(Up { axis, sign })
}

/// True when the input text sets `d=` to something other than an integer on some
/// `#@mkillum` line, i.e. when our BSDF mode is needed.
pub fn uses_bsdf(text: &str) -> bool {
    text.lines().any(|l| {
        let l = l.trim_start();
        l.strip_prefix("#@mkillum").is_some_and(|rest| {
            rest.split_whitespace().any(|t| {
                t.strip_prefix("d=")
                    .is_some_and(|v| !v.is_empty() && !is_integer(v))
            })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn command_line() {
        let Invocation::Run(a) = parse_command_line(&s(&[
            "-n", "2", "-ab", "1", "-u-", "s.oct", "<", "a.rad", "b.rad",
        ])) else {
            panic!()
        };
        assert_eq!(a.nproc, 2);
        assert_eq!(a.rtrace_opts, s(&["-ab", "1", "-u-"]));
        assert_eq!(a.octree, PathBuf::from("s.oct"));
        assert_eq!(
            a.inputs,
            vec![PathBuf::from("a.rad"), PathBuf::from("b.rad")]
        );
        assert!(matches!(
            parse_command_line(&s(&["-ab", "2", "-defaults"])),
            Invocation::Upstream(_)
        ));
        assert!(matches!(
            parse_command_line(&s(&[])),
            Invocation::Upstream(_)
        ));
        assert!(matches!(
            parse_command_line(&s(&["-ab"])),
            Invocation::Upstream(_)
        ));
    }

    #[test]
    fn variables() {
        let mut st = Settings::default();
        let o = apply_line(" i=void c=d d=lumi.xml s=40000 l+ u=+Y t=0.02", &mut st);
        assert_eq!(o.errors, 0, "{:?}", o.messages);
        assert_eq!(st.select, Select::Include("void".into()));
        assert_eq!(st.colour, Colour::Distribution);
        assert_eq!(st.bsdf.as_deref(), Some("lumi.xml"));
        assert_eq!(st.density, 48);
        assert_eq!(
            (st.samples, st.light, st.up.vector(), st.thickness),
            (40000, true, [0.0, 1.0, 0.0], 0.02)
        );
        let o = apply_line("d=16 s=4 c=x zz l m=", &mut st);
        assert_eq!(o.errors, 4);
        assert_eq!((st.density, st.bsdf.is_none(), st.samples), (16, true, 4));
        let o = apply_line("m=mm", &mut st);
        assert!(o.renamed && st.data_base == "mm");
        apply_line("f=ff", &mut st);
        apply_line("m=qq", &mut st);
        assert_eq!((st.material.as_str(), st.data_base.as_str()), ("qq", "ff"));
        assert_eq!(apply_line("u=Q t=-1 b=x", &mut st).errors, 3);
    }

    #[test]
    fn detects_bsdf_lines() {
        assert!(uses_bsdf("x\n  #@mkillum c=d d=a.xml\n"));
        assert!(!uses_bsdf("#@mkillum d=16 s=-3\n# d=a.xml\n"));
        assert!(!uses_bsdf("#@mkillum d=\n"));
    }

    #[test]
    fn block_choice() {
        let mut st = Settings::default();
        assert_eq!(st.block, Block::Auto);
        assert_eq!(apply_line("w=b", &mut st).errors, 0);
        assert_eq!(st.block, Block::Back);
        assert_eq!(apply_line("w=f", &mut st).errors, 0);
        assert_eq!(st.block, Block::Front);
        let o = apply_line("w=x", &mut st);
        assert_eq!(o.errors, 1);
        assert!(o.messages[0].contains("w=f"), "{:?}", o.messages);
        assert_eq!(st.block, Block::Front);
    }

    #[test]
    fn reflection_choice() {
        let mut st = Settings::default();
        assert_eq!(st.reflect, Reflect::Layer);
        for (v, r) in [("e", Reflect::Emitter), ("n", Reflect::None), ("r", Reflect::Layer)] {
            assert_eq!(apply_line(&format!("k={v}"), &mut st).errors, 0);
            assert_eq!(st.reflect, r);
        }
        let o = apply_line("k=x", &mut st);
        assert_eq!(o.errors, 1);
        assert!(o.messages[0].contains("k=e"), "{:?}", o.messages);
        assert_eq!(st.reflect, Reflect::Layer);
    }
}
