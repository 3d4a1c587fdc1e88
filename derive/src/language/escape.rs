//! Free text from a model file (its `title`, parameter `doc`s, its path) on its way into
//! generated code, pages and documents: one function per target, so that text can only ever be
//! text there. A model file may come from anyone; its names are validated identifiers, but its
//! prose is arbitrary.
//!
//! Every function first reduces the text to one line ([`line()`]): line breaks, other control
//! characters and the invisible bidirectional-override and zero-width characters (which can
//! make code read differently from what compiles) become single spaces. Then each target's
//! own comment or markup syntax is neutralised.

/// One line of plain text: control characters (C0, DEL, C1, among them CR, LF, NEL), the
/// Unicode line and paragraph separators, bidirectional controls and zero-width characters
/// become spaces; runs of spaces collapse to one; trimmed.
pub fn line(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut space = false;
    for c in s.chars() {
        let blank = c.is_control()
            || c.is_whitespace()
            || matches!(c,
                '\u{200B}'..='\u{200F}' // zero-width space/joiners, LRM, RLM
                | '\u{202A}'..='\u{202E}' // bidi embeddings and overrides
                | '\u{2060}'..='\u{2064}' // word joiner, invisible operators
                | '\u{2066}'..='\u{2069}' // bidi isolates
                | '\u{FEFF}');
        if blank {
            space = !out.is_empty();
        } else {
            if space {
                out.push(' ');
                space = false;
            }
            out.push(c);
        }
    }
    out
}

/// Text inside a C comment (`/* ... */` or `// ...`): one line; no `*/` or `/*` (which would
/// end or nest the comment), no backslash (which splices the next line into a `//` comment),
/// no `??` (trigraphs, which `-std=c99` enables: `??/` is a backslash).
pub fn c_comment(s: &str) -> String {
    let mut t = line(s).replace('\\', "/");
    while t.contains("*/") || t.contains("/*") || t.contains("??") {
        t = t
            .replace("*/", "* /")
            .replace("/*", "/ *")
            .replace("??", "? ?");
    }
    t
}

/// Text inside a Rust `//` comment or a `///` doc comment (rendered as Markdown by rustdoc):
/// one line; the punctuation that Markdown gives a meaning at any place in a line (code spans
/// and fences, which would become doctests; raw HTML; links; emphasis) is backslash-escaped,
/// so rustdoc shows it literally.
pub fn rust_doc(s: &str) -> String {
    let mut out = String::new();
    for c in line(s).chars() {
        if matches!(
            c,
            '\\' | '`' | '*' | '_' | '[' | ']' | '<' | '>' | '&' | '#' | '|' | '~' | '!' | '$'
        ) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// Text in a plain Rust `//` comment (not a doc): one line (a line break would end it).
pub fn rust_comment(s: &str) -> String {
    line(s)
}

/// Text after `%` in MATLAB/Octave: one line (a line break would end the comment; `%{` and
/// `%}` only act alone on a line, which a one-line comment after `% ` never is).
pub fn matlab_comment(s: &str) -> String {
    line(s)
}

/// Text in HTML element content or a quoted attribute value.
pub fn html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in line(s).chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// JSON text that is safe inside an HTML `<script type="application/json">` element: `<`, `>`
/// and `&` as `\u003c`, `\u003e`, `\u0026` (so no `</script>` or `<!--` can appear), and the
/// line separators U+2028, U+2029 escaped; still the same JSON value.
pub fn json_in_html(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    for c in json.chars() {
        match c {
            '<' => out.push_str("\\u003c"),
            '>' => out.push_str("\\u003e"),
            '&' => out.push_str("\\u0026"),
            '\u{2028}' => out.push_str("\\u2028"),
            '\u{2029}' => out.push_str("\\u2029"),
            c => out.push(c),
        }
    }
    out
}

/// Text in a Markdown document: one line, HTML-escaped (no raw HTML), and Markdown's own
/// punctuation backslash-escaped (no links, images, code or emphasis from the text).
pub fn markdown(s: &str) -> String {
    let mut out = String::new();
    for c in line(s).chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '\\' | '`' | '*' | '_' | '[' | ']' | '#' | '|' | '~' | '!' | '$' => {
                out.push('\\');
                out.push(c);
            }
            c => out.push(c),
        }
    }
    out
}

/// Text inside a Markdown code span (`` `...` ``) or an HTML comment of a document: one line,
/// no backtick (it would end the span) and no `--` (it would end the comment); the rest stays
/// literal there.
pub fn markdown_code(s: &str) -> String {
    let mut t = line(s).replace('`', "'");
    while t.contains("--") {
        t = t.replace("--", "-_-");
    }
    t
}

/// Text for a terminal: control characters (escape sequences among them) shown as `\u{..}`
/// instead of acting; line breaks and tabs kept.
pub fn terminal(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        let acts = (c.is_control() && c != '\n' && c != '\t')
            || matches!(c, '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}');
        if acts {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_without_controls() {
        assert_eq!(
            line("a\nb\r\rc\u{2028}d\u{202E}e\u{85}f\t g  "),
            "a b c d e f g"
        );
        assert_eq!(line("\n\n"), "");
    }

    #[test]
    fn c_comments_cannot_be_closed_or_spliced() {
        let t = c_comment("x */ int evil(void); /* y \\\n??/ ***/");
        assert!(!t.contains("*/") && !t.contains("/*") && !t.contains('\\'));
        assert!(!t.contains("??") && !t.contains('\n'));
        assert_eq!(c_comment("m/s^2 [kg*m^2]"), "m/s^2 [kg*m^2]");
        // Repeated until none is left (a replacement must not create a new one).
        assert!(!c_comment("*//*/").contains("*/"));
        assert!(!c_comment("???/").contains("??"));
    }

    #[test]
    fn rust_docs_have_no_markdown_code_or_html() {
        let t = rust_doc("```\nstd::process::exit(3);\n```<script>");
        assert!(!t.contains('\n'));
        assert!(t.starts_with("\\`\\`\\`"));
        assert!(t.contains("\\<script\\>"));
        assert_eq!(rust_doc("mass m"), "mass m");
    }

    #[test]
    fn html_and_json() {
        assert_eq!(
            html("a</title><script>\"'&"),
            "a&lt;/title&gt;&lt;script&gt;&quot;&#39;&amp;"
        );
        let j = json_in_html(r#"{"t":"</script><script>alert(1)</script>"}"#);
        assert!(!j.contains('<') && !j.contains('>'));
        assert_eq!(
            markdown("<b>x</b> [l](u)"),
            "&lt;b&gt;x&lt;/b&gt; \\[l\\](u)"
        );
    }

    #[test]
    fn code_spans_and_comments_stay_closed() {
        assert_eq!(markdown_code("wheel_frame.toml"), "wheel_frame.toml");
        let t = markdown_code("a`b--><script>---x");
        assert!(!t.contains('`') && !t.contains("--"), "{t}");
    }

    #[test]
    fn terminal_escapes_do_not_act() {
        assert_eq!(terminal("a\u{1b}[31mb\nc"), "a\\u{1b}[31mb\nc");
    }
}
