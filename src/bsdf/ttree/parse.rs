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
    let mut st = ReadState::default();
    loop {
        let at = r.buffer_position() as usize;
        let ev = r.read_event().map_err(|e| cx.err((r.error_position() as usize).min(text.len()), format!("malformed XML: {e}")))?;
        match ev {
            Event::Start(e) => st.start(e.local_name().as_ref().to_string(), at),
            Event::Text(t) => {
                let raw = t.into_inner();
                let s: &str = match &raw {
                    std::borrow::Cow::Borrowed(s) => s,
                    std::borrow::Cow::Owned(s) => s.as_str(),
                };
                st.text(text, s, at);
            }
            Event::End(_) => st.end(&cx)?,
            Event::Eof => break,
            _ => {}
        }
    }
    st.finish(&cx)
}

/// What the reader has collected so far.
#[derive(Default)]
struct ReadState {
    /// Open elements: name and offset.
    stack: Vec<(String, usize)>,
    /// Text of the innermost element.
    buf: String,
    /// Byte range of the ScatteringData text.
    data: Option<(usize, usize)>,
    ndim: Option<usize>,
    material: Material,
    notes: Vec<String>,
    wavelength: Option<String>,
    dir: Option<(String, usize)>,
    basis: Option<String>,
    blocks: Vec<TreeBlock>,
    negatives: usize,
}

impl ReadState {
    fn start(&mut self, name: String, at: usize) {
        self.buf.clear();
        if name == "WavelengthDataBlock" {
            self.dir = None;
            self.basis = None;
            self.data = None;
        }
        self.stack.push((name, at));
    }

    /// Text `s` of the file `text`: a tree's is kept as its byte range (it may be large).
    fn text(&mut self, text: &str, s: &str, at: usize) {
        if self.stack.last().is_some_and(|(n, _)| n == "ScatteringData") {
            let off = (s.as_ptr() as usize).wrapping_sub(text.as_ptr() as usize);
            let off = if off <= text.len() { off } else { at };
            self.data = Some(match self.data {
                Some((a, _)) => (a, off + s.len()),
                None => (off, off + s.len()),
            });
        } else {
            self.buf.push_str(s);
        }
    }

    fn end(&mut self, cx: &Ctx) -> Result<(), Error> {
        let (name, start) = self.stack.pop().expect("quick-xml checks end names");
        let parent = self.stack.last().map(|s| s.0.as_str());
        let t = std::mem::take(&mut self.buf).trim().to_string();
        match (name.as_str(), parent) {
            ("IncidentDataStructure", _) => {
                self.ndim = Some(match t.as_str() {
                    "TensorTree3" => 3,
                    "TensorTree4" => 4,
                    s => return Err(cx.err(start, format!("IncidentDataStructure '{s}': expected TensorTree3 or TensorTree4"))),
                })
            }
            ("Name", Some("Material")) => self.material.name = t,
            ("Manufacturer", Some("Material")) => self.material.manufacturer = t,
            ("DeviceType", Some("Material")) => self.material.device_type = t,
            ("Wavelength", Some("WavelengthData")) => self.wavelength = Some(t),
            ("WavelengthDataDirection", _) => self.dir = Some((t, start)),
            ("AngleBasis", Some("WavelengthDataBlock")) => self.basis = Some(t),
            ("WavelengthDataBlock", _) => self.block_end(cx, start)?,
            _ => {}
        }
        Ok(())
    }

    /// A WavelengthDataBlock closes at `start`: a Visible one is a tree; another is noted.
    fn block_end(&mut self, cx: &Ctx, start: usize) -> Result<(), Error> {
        let w = self.wavelength.clone().unwrap_or_default();
        if w != "Visible" {
            let what = if w == "CIE-u" || w == "CIE-v" { "colour" } else { "not photopic" };
            let n = format!("'{w}' block ignored ({what}; Visible drives luminance)");
            if !self.notes.contains(&n) {
                self.notes.push(n);
            }
            return Ok(());
        }
        let p = Pending { dir: self.dir.take(), basis: self.basis.take(), data: self.data.take() };
        let (block, neg) = visible_block(cx, self.ndim, p, start, &self.blocks)?;
        self.negatives += neg;
        self.blocks.push(block);
        Ok(())
    }

    fn finish(self, cx: &Ctx) -> Result<TreeFile, Error> {
        let (text, file) = (cx.text, cx.file);
        if let Some((name, at)) = self.stack.last() {
            return Err(cx.err(text.len(), format!("file ends inside <{name}> (opened at line {})", line_col(text, *at).0)));
        }
        let Some(ndim) = self.ndim else {
            return Err(Error::invalid(file, "missing IncidentDataStructure"));
        };
        if self.blocks.is_empty() {
            return Err(Error::invalid(file, "no Visible tensor-tree block"));
        }
        let mut notes = self.notes;
        if self.negatives > 0 {
            notes.push(format!("{} negative values read as 0 (as Radiance does)", self.negatives));
        }
        Ok(TreeFile { material: self.material, ndim, blocks: self.blocks, notes })
    }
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
