//! # sheave-plot
//!
//! The one SVG document writer of sheave (figures of the reproductions, the
//! identification plots, the diagnosis report): a string builder that escapes text,
//! prints every number through one finite-value guard, and writes elements in a
//! fixed attribute order, so that the bytes of a figure depend only on its values.
//! It knows nothing of plots' content: scales, ticks and colour maps stay with the
//! figures that use them.
//!
//! ```
//! use sheave_plot::{Prec, Svg};
//! let mut svg = Svg::new();
//! svg.root(200.0, 100.0, true).attr("font-size", "12").open();
//! svg.rect(10.0, 10.0, 50.0, 20.0, Prec::Fixed(1)).attr("fill", "white").end();
//! svg.text_at(100.0, 50.0, "middle", Prec::Fixed(1)).text("a < b");
//! let out = svg.finish();
//! assert!(out.contains(r#"<rect x="10.0" y="10.0" width="50.0" height="20.0" fill="white"/>"#));
//! assert!(out.contains(">a &lt; b</text>"));
//! assert!(out.ends_with("</svg>\n"));
//! ```

#![deny(missing_docs)]

use std::fmt::Write as _;

/// The SVG namespace, the `xmlns` of the root element.
pub const SVG_NS: &str = "http://www.w3.org/2000/svg";

/// The largest coordinate magnitude the writer prints (assumed: no figure of sheave
/// is larger than 1e5 px; a value beyond it is a scale gone wrong, clamped so the
/// document stays readable).
pub const MAX_COORDINATE: f64 = 1e5;

/// How a number is printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prec {
    /// Rust's shortest round-trip form (`{}`): `760`, `0.25`.
    Shortest,
    /// A fixed number of decimals (`{:.N}`).
    Fixed(usize),
}

/// A number safe to print: NaN becomes 0, and the value is clamped to
/// `±MAX_COORDINATE` (so infinities become the bound).
pub fn finite(v: f64) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-MAX_COORDINATE, MAX_COORDINATE)
    }
}

/// `v` through [`finite`], printed with `prec`.
pub fn num(v: f64, prec: Prec) -> String {
    let v = finite(v);
    match prec {
        Prec::Shortest => format!("{v}"),
        Prec::Fixed(p) => format!("{v:.p$}"),
    }
}

/// `s` with the XML special characters `& < > "` escaped (text and attribute values).
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// An SVG document under construction.
#[derive(Clone, Debug, Default)]
pub struct Svg {
    out: String,
    compact: bool,
}

impl Svg {
    /// An empty document that ends every element with a line break.
    pub fn new() -> Svg {
        Svg::default()
    }

    /// An empty document without line breaks between elements (the whole figure on
    /// one line, then the final line break of [`Svg::finish`]).
    pub fn compact() -> Svg {
        Svg {
            out: String::new(),
            compact: true,
        }
    }

    fn newline(&mut self) {
        if !self.compact {
            self.out.push('\n');
        }
    }

    /// The XML declaration `<?xml version="1.0" encoding="UTF-8"?>` and a line break.
    pub fn xml_declaration(&mut self) {
        self.out
            .push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    }

    /// Starts an element `<name`; add attributes, then [`Element::end`] (empty
    /// element), [`Element::open`] (children follow, [`Svg::close`] ends it),
    /// [`Element::text`] or [`Element::title`].
    pub fn el(&mut self, name: &str) -> Element<'_> {
        self.out.push('<');
        self.out.push_str(name);
        Element {
            svg: self,
            name: name.to_string(),
        }
    }

    /// Closes an element opened with [`Element::open`]: `</name>`.
    pub fn close(&mut self, name: &str) {
        let _ = write!(self.out, "</{name}>");
        self.newline();
    }

    /// The root `<svg xmlns=... width height>`, `view_box` adding
    /// `viewBox="0 0 width height"`; sizes in the shortest form.
    pub fn root(&mut self, width: f64, height: f64, view_box: bool) -> Element<'_> {
        let e = self
            .el("svg")
            .attr("xmlns", SVG_NS)
            .num("width", width, Prec::Shortest)
            .num("height", height, Prec::Shortest);
        if view_box {
            let v = format!(
                "0 0 {} {}",
                num(width, Prec::Shortest),
                num(height, Prec::Shortest)
            );
            e.attr("viewBox", &v)
        } else {
            e
        }
    }

    /// `<rect x y width height` (negative sizes printed as 0); add the fill.
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, prec: Prec) -> Element<'_> {
        self.el("rect")
            .num("x", x, prec)
            .num("y", y, prec)
            .num("width", finite(w).max(0.0), prec)
            .num("height", finite(h).max(0.0), prec)
    }

    /// `<line x1 y1 x2 y2`; add the stroke.
    pub fn line(&mut self, from: [f64; 2], to: [f64; 2], prec: Prec) -> Element<'_> {
        self.el("line")
            .num("x1", from[0], prec)
            .num("y1", from[1], prec)
            .num("x2", to[0], prec)
            .num("y2", to[1], prec)
    }

    /// `<polyline points="x,y x,y ..."`; add the stroke (and `fill="none"`).
    pub fn polyline(&mut self, points: &[[f64; 2]], prec: Prec) -> Element<'_> {
        let p: Vec<String> = points
            .iter()
            .map(|[x, y]| format!("{},{}", num(*x, prec), num(*y, prec)))
            .collect();
        self.el("polyline").attr("points", &p.join(" "))
    }

    /// `<path d="Mx,y Lx,y ..."` through `points` (an empty `d` for none); add the
    /// stroke (and `fill="none"`).
    pub fn path(&mut self, points: &[[f64; 2]], prec: Prec) -> Element<'_> {
        let mut d = String::new();
        for (k, [x, y]) in points.iter().enumerate() {
            let cmd = if k == 0 { "M" } else { " L" };
            let _ = write!(d, "{cmd}{},{}", num(*x, prec), num(*y, prec));
        }
        self.el("path").attr("d", &d)
    }

    /// `<circle cx cy r`; add the fill.
    pub fn circle(&mut self, c: [f64; 2], r: f64, prec: Prec) -> Element<'_> {
        self.el("circle")
            .num("cx", c[0], prec)
            .num("cy", c[1], prec)
            .num("r", r, Prec::Shortest)
    }

    /// `<text x y text-anchor`; finish with [`Element::text`].
    pub fn text_at(&mut self, x: f64, y: f64, anchor: &str, prec: Prec) -> Element<'_> {
        self.el("text")
            .num("x", x, prec)
            .num("y", y, prec)
            .attr("text-anchor", anchor)
    }

    /// The document: what was written, then `</svg>` and a line break.
    pub fn finish(mut self) -> String {
        self.out.push_str("</svg>\n");
        self.out
    }
}

/// An element whose start tag is being written (attributes in call order).
#[must_use = "an element must be ended: end, open, text or title"]
pub struct Element<'a> {
    svg: &'a mut Svg,
    name: String,
}

impl Element<'_> {
    /// ` name="value"`, the value escaped.
    pub fn attr(self, name: &str, value: &str) -> Self {
        let _ = write!(self.svg.out, " {name}=\"{}\"", escape(value));
        self
    }

    /// ` name="v"`, `v` printed by [`num`].
    pub fn num(self, name: &str, v: f64, prec: Prec) -> Self {
        let _ = write!(self.svg.out, " {name}=\"{}\"", num(v, prec));
        self
    }

    /// ` transform="rotate(deg cx cy)"`, the angle in the shortest form.
    pub fn rotate(self, deg: f64, c: [f64; 2], prec: Prec) -> Self {
        let v = format!(
            "rotate({} {} {})",
            num(deg, Prec::Shortest),
            num(c[0], prec),
            num(c[1], prec)
        );
        self.attr("transform", &v)
    }

    /// Ends an empty element: `/>`.
    pub fn end(self) {
        self.svg.out.push_str("/>");
        self.svg.newline();
    }

    /// Ends the start tag (`>`); children follow, [`Svg::close`] ends the element.
    pub fn open(self) {
        self.svg.out.push('>');
        self.svg.newline();
    }

    /// The element with the escaped text `content`: `>content</name>`.
    pub fn text(self, content: &str) {
        let _ = write!(self.svg.out, ">{}</{}>", escape(content), self.name);
        self.svg.newline();
    }

    /// The element with a tooltip: `><title>content</title></name>`.
    pub fn title(self, content: &str) {
        let _ = write!(
            self.svg.out,
            "><title>{}</title></{}>",
            escape(content),
            self.name
        );
        self.svg.newline();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_guarded_and_formatted() {
        assert_eq!(num(760.0, Prec::Shortest), "760");
        assert_eq!(num(0.25, Prec::Shortest), "0.25");
        assert_eq!(num(1.25, Prec::Fixed(1)), "1.2");
        assert_eq!(num(2.0, Prec::Fixed(2)), "2.00");
        assert_eq!(num(f64::NAN, Prec::Fixed(1)), "0.0");
        assert_eq!(num(f64::INFINITY, Prec::Shortest), "100000");
        assert_eq!(num(f64::NEG_INFINITY, Prec::Fixed(1)), "-100000.0");
    }

    #[test]
    fn text_and_attributes_are_escaped() {
        assert_eq!(escape(r#"a<b & "c">"#), "a&lt;b &amp; &quot;c&quot;&gt;");
        let mut svg = Svg::new();
        svg.el("g").attr("id", "x\"y").open();
        svg.text_at(1.0, 2.0, "end", Prec::Fixed(1))
            .rotate(-90.0, [1.0, 2.0], Prec::Fixed(1))
            .text("<tau>");
        svg.close("g");
        assert_eq!(
            svg.finish(),
            "<g id=\"x&quot;y\">\n<text x=\"1.0\" y=\"2.0\" text-anchor=\"end\" transform=\"rotate(-90 1.0 2.0)\">&lt;tau&gt;</text>\n</g>\n</svg>\n"
        );
    }

    #[test]
    fn a_document_with_every_helper() {
        let mut svg = Svg::compact();
        svg.xml_declaration();
        svg.root(640.0, 420.0, true).open();
        svg.rect(0.0, 0.0, -3.0, f64::NAN, Prec::Fixed(1))
            .attr("fill", "white")
            .end();
        svg.line([0.0, 1.0], [2.0, 3.0], Prec::Shortest)
            .attr("stroke", "black")
            .end();
        svg.polyline(&[[0.0, 0.5], [1.0, f64::NAN]], Prec::Fixed(1))
            .attr("fill", "none")
            .end();
        svg.path(&[[0.0, 1.0], [2.5, 3.0], [4.0, 5.0]], Prec::Fixed(1))
            .attr("fill", "none")
            .end();
        svg.circle([1.0, 2.0], 3.0, Prec::Fixed(2))
            .title("(1, 2) m");
        let out = svg.finish();
        assert_eq!(
            out,
            concat!(
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n",
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"640\" height=\"420\" viewBox=\"0 0 640 420\">",
                "<rect x=\"0.0\" y=\"0.0\" width=\"0.0\" height=\"0.0\" fill=\"white\"/>",
                "<line x1=\"0\" y1=\"1\" x2=\"2\" y2=\"3\" stroke=\"black\"/>",
                "<polyline points=\"0.0,0.5 1.0,0.0\" fill=\"none\"/>",
                "<path d=\"M0.0,1.0 L2.5,3.0 L4.0,5.0\" fill=\"none\"/>",
                "<circle cx=\"1.00\" cy=\"2.00\" r=\"3\"><title>(1, 2) m</title></circle>",
                "</svg>\n"
            )
        );
    }
}
