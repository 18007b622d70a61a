//! The tensor-tree reader: the XML around the trees, the trees' own `{ … }` syntax, and
//! errors with line and column.

use super::*;

/// True when the text declares a tensor tree (cheap test before a full parse).
pub fn is_tree(text: &str) -> bool {
    text.find("<IncidentDataStructure>").is_some_and(|p| text[p + 23..].trim_start().starts_with("TensorTree"))
}

fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text.as_bytes()[..at.min(text.len())];
    let line = 1 + before.iter().filter(|&&c| c == b'\n').count();
    let start = before.iter().rposition(|&c| c == b'\n').map_or(0, |p| p + 1);
    (line, 1 + text[start..at.min(text.len())].chars().count())
}

pub(super) struct Ctx<'a> {
    pub(super) text: &'a str,
    pub(super) file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, at: usize, what: impl Into<String>) -> Error {
        let (line, col) = line_col(self.text, at);
        Error::parse(self.file, line, col, what)
    }
}

/// Tokens of a ScatteringData: '{', '}', or a number, with their offsets.
struct Lexer<'a> {
    s: &'a [u8],
    pos: usize,
    base: usize,
}

#[derive(Debug, PartialEq)]
enum Tok<'a> {
    Open,
    Close,
    Word(&'a str),
    End,
}

impl<'a> Lexer<'a> {
    fn skip(&mut self) {
        while self.pos < self.s.len() && (self.s[self.pos].is_ascii_whitespace() || self.s[self.pos] == b',') {
            self.pos += 1;
        }
    }
    fn peek(&mut self) -> (Tok<'a>, usize) {
        self.skip();
        let at = self.base + self.pos;
        match self.s.get(self.pos) {
            None => (Tok::End, at),
            Some(b'{') => (Tok::Open, at),
            Some(b'}') => (Tok::Close, at),
            Some(_) => {
                let st = self.pos;
                let mut e = st;
                while e < self.s.len() && !matches!(self.s[e], b'{' | b'}' | b',') && !self.s[e].is_ascii_whitespace() {
                    e += 1;
                }
                (Tok::Word(std::str::from_utf8(&self.s[st..e]).unwrap_or("?")), at)
            }
        }
    }
    fn next(&mut self) -> (Tok<'a>, usize) {
        let t = self.peek();
        self.pos += match &t.0 {
            Tok::End => 0,
            Tok::Open | Tok::Close => 1,
            Tok::Word(w) => w.len(),
        };
        t
    }
}

fn parse_node(cx: &Ctx, lx: &mut Lexer, nd: usize, depth: usize, negatives: &mut usize) -> Result<Node, Error> {
    let (t, at) = lx.next();
    if t != Tok::Open {
        return Err(cx.err(at, format!("tensor tree: expected '{{', found {}", show(&t))));
    }
    if depth > 24 {
        return Err(cx.err(at, "tensor tree nested more than 24 levels deep"));
    }
    let (t, at2) = lx.peek();
    let node = if t == Tok::Open {
        let mut kids = Vec::with_capacity(1 << nd);
        while kids.len() < 1 << nd {
            if lx.peek().0 != Tok::Open {
                let (t, a) = lx.peek();
                return Err(cx.err(
                    a,
                    format!("tensor tree: a branch needs {} child nodes {{ }} (TensorTree{nd}), found {} and then {}", 1 << nd, kids.len(), show(&t)),
                ));
            }
            kids.push(parse_node(cx, lx, nd, depth + 1, negatives)?);
        }
        Node::Branch(kids)
    } else {
        let mut v = Vec::new();
        loop {
            match lx.peek() {
                (Tok::Word(w), a) => {
                    let x: f32 = w.parse().map_err(|_| cx.err(a, format!("tensor tree: '{w}' is not a number")))?;
                    if !x.is_finite() {
                        return Err(cx.err(a, format!("tensor tree: value '{w}' is not a finite number")));
                    }
                    if x < 0.0 {
                        *negatives += 1;
                    }
                    v.push(x.max(0.0));
                    lx.next();
                }
                (Tok::Open, a) => {
                    return Err(cx.err(a, "tensor tree: '{' among leaf values (a node holds either child nodes or values)"));
                }
                _ => break,
            }
        }
        let mut lg = 0u32;
        while (1usize << (nd as u32 * lg)) < v.len() && lg < 12 {
            lg += 1;
        }
        if v.len() != 1usize << (nd as u32 * lg) {
            return Err(cx.err(
                at2,
                format!("tensor tree: a leaf grid of {} values; TensorTree{nd} needs 2^({nd}k) values (1, {}, {}, ...)", v.len(), 1 << nd, 1 << (2 * nd)),
            ));
        }
        Node::Grid(lg, v)
    };
    let (t, a) = lx.next();
    if t != Tok::Close {
        return Err(cx.err(a, format!("tensor tree: expected '}}', found {}", show(&t))));
    }
    Ok(node)
}

fn show(t: &Tok) -> String {
    match t {
        Tok::Open => "'{'".into(),
        Tok::Close => "'}'".into(),
        Tok::Word(w) => format!("'{w}'"),
        Tok::End => "the end of ScatteringData (truncated tree?)".into(),
    }
}

/// Parses one ScatteringData text (at byte offset `base` of the file) as a tree.
pub(super) fn parse_tree(cx: &Ctx, s: &str, base: usize, nd: usize) -> Result<(Tree, usize), Error> {
    let mut lx = Lexer { s: s.as_bytes(), pos: 0, base };
    let mut negatives = 0;
    let root = parse_node(cx, &mut lx, nd, 0, &mut negatives)?;
    if let (t @ (Tok::Word(_) | Tok::Open | Tok::Close), a) = lx.peek() {
        return Err(cx.err(a, format!("tensor tree: {} after the end of the tree", show(&t))));
    }
    Ok((Tree { ndim: nd, root }, negatives))
}

/// Reads a tensor-tree file from text.
pub fn read_str(text: &str, file: &str) -> Result<TreeFile, Error> {
    let cx = Ctx { text, file };
    let mut r = quick_xml::Reader::from_str(text);
    r.config_mut().check_end_names = true;
    let mut stack: Vec<(String, usize)> = Vec::new();
    let mut buf = String::new();
    let mut data: Option<(usize, usize)> = None; // byte range of ScatteringData text
    let mut ndim = None;
    let mut material = Material::default();
    let mut notes = Vec::new();
    let mut wavelength: Option<String> = None;
    let mut dir: Option<(String, usize)> = None;
    let mut basis: Option<String> = None;
    let mut blocks: Vec<TreeBlock> = Vec::new();
    let mut negatives = 0;
    loop {
        let at = r.buffer_position() as usize;
        let ev = r.read_event().map_err(|e| cx.err((r.error_position() as usize).min(text.len()), format!("malformed XML: {e}")))?;
        match ev {
            Event::Start(e) => {
                let name = e.local_name().as_ref().to_string();
                buf.clear();
                if name == "WavelengthDataBlock" {
                    dir = None;
                    basis = None;
                    data = None;
                }
                stack.push((name, at));
            }
            Event::Text(t) => {
                let raw = t.into_inner();
                let s: &str = match &raw {
                    std::borrow::Cow::Borrowed(s) => s,
                    std::borrow::Cow::Owned(s) => s.as_str(),
                };
                if stack.last().is_some_and(|(n, _)| n == "ScatteringData") {
                    let off = (s.as_ptr() as usize).wrapping_sub(text.as_ptr() as usize);
                    let off = if off <= text.len() { off } else { at };
                    data = Some(match data {
                        Some((a, _)) => (a, off + s.len()),
                        None => (off, off + s.len()),
                    });
                } else {
                    buf.push_str(s);
                }
            }
            Event::End(_) => {
                let (name, start) = stack.pop().expect("quick-xml checks end names");
                let parent = stack.last().map(|s| s.0.as_str());
                let t = std::mem::take(&mut buf).trim().to_string();
                match (name.as_str(), parent) {
                    ("IncidentDataStructure", _) => {
                        ndim = Some(match t.as_str() {
                            "TensorTree3" => 3,
                            "TensorTree4" => 4,
                            s => return Err(cx.err(start, format!("IncidentDataStructure '{s}': expected TensorTree3 or TensorTree4"))),
                        })
                    }
                    ("Name", Some("Material")) => material.name = t,
                    ("Manufacturer", Some("Material")) => material.manufacturer = t,
                    ("DeviceType", Some("Material")) => material.device_type = t,
                    ("Wavelength", Some("WavelengthData")) => wavelength = Some(t),
                    ("WavelengthDataDirection", _) => dir = Some((t, start)),
                    ("AngleBasis", Some("WavelengthDataBlock")) => basis = Some(t),
                    ("WavelengthDataBlock", _) => {
                        let w = wavelength.clone().unwrap_or_default();
                        if w != "Visible" {
                            let what = if w == "CIE-u" || w == "CIE-v" { "colour" } else { "not photopic" };
                            let n = format!("'{w}' block ignored ({what}; Visible drives luminance)");
                            if !notes.contains(&n) {
                                notes.push(n);
                            }
                            continue;
                        }
                        let p = Pending { dir: dir.take(), basis: basis.take(), data: data.take() };
                        let (block, neg) = visible_block(&cx, ndim, p, start, &blocks)?;
                        negatives += neg;
                        blocks.push(block);
                    }
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some((name, at)) = stack.last() {
        return Err(cx.err(text.len(), format!("file ends inside <{name}> (opened at line {})", line_col(text, *at).0)));
    }
    let Some(ndim) = ndim else {
        return Err(Error::invalid(file, "missing IncidentDataStructure"));
    };
    if blocks.is_empty() {
        return Err(Error::invalid(file, "no Visible tensor-tree block"));
    }
    if negatives > 0 {
        notes.push(format!("{negatives} negative values read as 0 (as Radiance does)"));
    }
    Ok(TreeFile { material, ndim, blocks, notes })
}

/// What a WavelengthDataBlock has collected when it closes.
struct Pending {
    dir: Option<(String, usize)>,
    basis: Option<String>,
    data: Option<(usize, usize)>,
}

/// A Visible WavelengthDataBlock closing at `start`: its checks, then its tree and the count
/// of its negative values.
fn visible_block(cx: &Ctx, ndim: Option<usize>, p: Pending, start: usize, blocks: &[TreeBlock]) -> Result<(TreeBlock, usize), Error> {
    let Some(nd) = ndim else {
        return Err(cx.err(start, "WavelengthDataBlock before IncidentDataStructure TensorTree3/4"));
    };
    let Some((d, dat)) = p.dir else {
        return Err(cx.err(start, "WavelengthDataBlock without a WavelengthDataDirection"));
    };
    let direction = Direction::parse(&d).ok_or_else(|| {
        cx.err(dat, format!("WavelengthDataDirection '{d}': expected Transmission Front, Transmission Back, Reflection Front or Reflection Back"))
    })?;
    match p.basis {
        Some(b) if b == "LBNL/Shirley-Chiu" => {}
        Some(b) => return Err(cx.err(start, format!("tensor tree with AngleBasis '{b}': expected LBNL/Shirley-Chiu"))),
        None => return Err(cx.err(start, "tensor-tree WavelengthDataBlock without an AngleBasis (LBNL/Shirley-Chiu)")),
    }
    let Some((a, b)) = p.data else {
        return Err(cx.err(start, "WavelengthDataBlock without ScatteringData"));
    };
    if blocks.iter().any(|x| x.direction == direction) {
        return Err(cx.err(start, format!("a second '{}' block for Visible", direction.as_str())));
    }
    let (tree, neg) = parse_tree(cx, &cx.text[a..b], a, nd)?;
    Ok((TreeBlock { direction, tree }, neg))
}
