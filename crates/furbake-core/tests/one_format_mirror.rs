//! One format contract, one mirror (ARCHITECTURE.md): `furbake_core::format` is the one place
//! the attribute names are typed, and the generated name modules of the ports
//! (`format::ports`) the one place a port finds them. This walks the source of every crate
//! and port and fails, naming file:line, for any string literal (comments skipped) equal to a
//! fur attribute's glTF name, a version-1 name, or the spelling an engine's importer gives one
//! (three's `'uv1'`, `'_fur'`; Blender's `"UVMap.001"`), and for a three.js
//! `.attributes.uv1` property or GLSL `attribute vec2 uv1;` declaration typed by hand.
//!
//! Walked: `crates/*/src`, `src/`, `benches/` (their support builds the inputs the benches
//! bake, as `demo.rs` does), `engines/bevy/src`, `engines/three/*.js` and
//! `engines/blender/furbake_blender/*.py` but the generated modules. Not walked: `tests/`
//! directories and Rust `#[cfg(test)]` items, whose hand-written inputs and expectations are
//! meant to state the names literally (a test that spells `"_FUR"` checks the mirror), and
//! `fuzz/`, cargo-fuzz's own crate outside the workspace, whose targets are test inputs too.

use std::path::{Path, PathBuf};

use furbake_core::format::{ports, v1, Attribute};

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Lang {
    Rust,
    Js,
    Python,
}

/// One string literal: its first line (1-based), its text between the quotes (escapes kept),
/// whether it is one piece of a JS template with substitutions (then never a whole name), and
/// the code just before it.
#[derive(Debug)]
struct Literal {
    line: usize,
    text: String,
    piece: bool,
    before: String,
}

/// A source's string literals, and its code with literals and comments blanked (newlines
/// kept, so positions keep their lines).
struct Lexed {
    literals: Vec<Literal>,
    code: String,
}

fn line_of(chars: &[char], at: usize) -> usize {
    1 + chars[..at].iter().filter(|&&c| c == '\n').count()
}

/// The code before `at` on its line, comments and literals blanked.
fn before(code: &[char], at: usize) -> String {
    let start = code[..at]
        .iter()
        .rposition(|&c| c == '\n')
        .map_or(0, |i| i + 1);
    code[start..at].iter().collect()
}

fn blank(code: &mut [char], from: usize, to: usize) {
    for c in &mut code[from..to] {
        if *c != '\n' {
            *c = ' ';
        }
    }
}

/// The end (exclusive) of a quoted string from `open` (the opening quote) closed by `quote`,
/// `\` escaping the next character; `len` is the quote's length (3 for Python's triple).
fn quoted_end(s: &[char], open: usize, quote: &[char]) -> usize {
    let mut i = open + quote.len();
    while i < s.len() {
        if s[i] == '\\' {
            i += 2;
            continue;
        }
        if s[i..].starts_with(quote) {
            return i + quote.len();
        }
        i += 1;
    }
    s.len()
}

/// Records the literal `s[from..to]` whose text lies between `open` and `close` quote
/// characters, and blanks it in `code`.
#[allow(clippy::too_many_arguments)]
fn record(
    literals: &mut Vec<Literal>,
    s: &[char],
    code: &mut [char],
    (from, to): (usize, usize),
    (open, close): (usize, usize),
    piece: bool,
    keep: bool,
) {
    if keep {
        let text_end = to.saturating_sub(close).max(from + open);
        literals.push(Literal {
            line: line_of(s, from),
            text: s[from + open..text_end].iter().collect(),
            piece,
            before: before(code, from),
        });
    }
    blank(code, from, to);
}

fn lex(src: &str, lang: Lang) -> Lexed {
    let s: Vec<char> = src.chars().collect();
    let mut code = s.clone();
    let mut literals = Vec::new();
    // Rust: `#[cfg(test)]` seen, and the brace depth at which a skipped test item's block
    // opened. JS: the brace depths at which a template's `${` opened.
    let (mut cfg_test, mut skip_from, mut depth) = (false, None::<(usize, usize)>, 0usize);
    let mut templates: Vec<usize> = Vec::new();
    let mut last_significant = '\0';
    let mut i = 0;
    while i < s.len() {
        let c = s[i];
        let next = s.get(i + 1).copied().unwrap_or('\0');
        // Comments.
        let line_comment = match lang {
            Lang::Python => c == '#',
            _ => c == '/' && next == '/',
        };
        if line_comment {
            let end = s[i..]
                .iter()
                .position(|&c| c == '\n')
                .map_or(s.len(), |p| i + p);
            blank(&mut code, i, end);
            i = end;
            continue;
        }
        if lang != Lang::Python && c == '/' && next == '*' {
            let (mut nest, mut j) = (0usize, i);
            while j < s.len() {
                if s[j] == '/' && s.get(j + 1) == Some(&'*') {
                    nest += 1;
                    j += 2;
                } else if s[j] == '*' && s.get(j + 1) == Some(&'/') {
                    nest -= 1;
                    j += 2;
                    if nest == 0 || lang == Lang::Js {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut code, i, j);
            i = j;
            continue;
        }
        match lang {
            Lang::Rust => {
                if c == '#' && s[i..].iter().take(12).collect::<String>() == "#[cfg(test)]" {
                    cfg_test = true;
                    i += 12;
                    continue;
                }
                if c.is_alphabetic() || c == '_' {
                    let start = i;
                    while i < s.len() && (s[i].is_alphanumeric() || s[i] == '_') {
                        i += 1;
                    }
                    let ident: String = s[start..i].iter().collect();
                    let hashes = s[i..].iter().take_while(|&&c| c == '#').count();
                    if matches!(ident.as_str(), "r" | "br" | "cr")
                        && s.get(i + hashes) == Some(&'"')
                    {
                        let close: Vec<char> = std::iter::once('"')
                            .chain(std::iter::repeat_n('#', hashes))
                            .collect();
                        let open = i + hashes;
                        let end = s[open + 1..]
                            .windows(close.len())
                            .position(|w| w == close.as_slice())
                            .map_or(s.len(), |p| open + 1 + p + close.len());
                        record(
                            &mut literals,
                            &s,
                            &mut code,
                            (start, end),
                            (open + 1 - start, close.len()),
                            false,
                            skip_from.is_none(),
                        );
                        i = end;
                    } else if matches!(ident.as_str(), "b" | "c") && s.get(i) == Some(&'"') {
                        let end = quoted_end(&s, i, &['"']);
                        let keep = skip_from.is_none();
                        record(&mut literals, &s, &mut code, (i, end), (1, 1), false, keep);
                        i = end;
                    }
                    last_significant = 'a';
                    continue;
                }
                if c == '\'' {
                    // A char literal ('x', '\n', '"') or a lifetime ('a).
                    let end = if next == '\\' {
                        quoted_end(&s, i, &['\''])
                    } else if s.get(i + 2) == Some(&'\'') {
                        i + 3
                    } else {
                        i + 1
                    };
                    blank(&mut code, i, end);
                    i = end;
                    continue;
                }
                if c == '"' {
                    let end = quoted_end(&s, i, &['"']);
                    let keep = skip_from.is_none();
                    record(&mut literals, &s, &mut code, (i, end), (1, 1), false, keep);
                    i = end;
                    continue;
                }
                match c {
                    '{' => {
                        if cfg_test && skip_from.is_none() {
                            skip_from = Some((depth, i));
                            cfg_test = false;
                        }
                        depth += 1;
                    }
                    '}' => {
                        depth = depth.saturating_sub(1);
                        if let Some((d, _)) = skip_from {
                            if d == depth {
                                skip_from = None;
                            }
                        }
                    }
                    ';' if skip_from.is_none() => cfg_test = false,
                    _ => {}
                }
                i += 1;
            }
            Lang::Js => {
                if c == '\'' || c == '"' {
                    let end = quoted_end(&s, i, &[c]);
                    record(&mut literals, &s, &mut code, (i, end), (1, 1), false, true);
                    i = end;
                    last_significant = 'a';
                    continue;
                }
                if c == '`' || (c == '}' && templates.last() == Some(&depth)) {
                    // A template literal, or its text after a substitution.
                    if c == '}' {
                        templates.pop();
                    }
                    let mut j = i + 1;
                    let mut substituted = c == '}';
                    loop {
                        if j >= s.len() {
                            break;
                        }
                        if s[j] == '\\' {
                            j += 2;
                        } else if s[j] == '`' {
                            j += 1;
                            break;
                        } else if s[j] == '$' && s.get(j + 1) == Some(&'{') {
                            templates.push(depth);
                            substituted = true;
                            j += 2;
                            break;
                        } else {
                            j += 1;
                        }
                    }
                    let closes = s[j - 1] == '`';
                    let close = if closes { 1 } else { 2 };
                    let piece = substituted || !closes;
                    record(
                        &mut literals,
                        &s,
                        &mut code,
                        (i, j),
                        (1, close),
                        piece,
                        true,
                    );
                    i = j;
                    last_significant = 'a';
                    continue;
                }
                if c == '/' && "(,=:[!&|?{};+-*%<>~^\0".contains(last_significant) {
                    // A regular expression literal.
                    let mut j = i + 1;
                    let mut class = false;
                    while j < s.len() && s[j] != '\n' {
                        match s[j] {
                            '\\' => j += 1,
                            '[' => class = true,
                            ']' => class = false,
                            '/' if !class => break,
                            _ => {}
                        }
                        j += 1;
                    }
                    blank(&mut code, i, (j + 1).min(s.len()));
                    i = j + 1;
                    last_significant = 'a';
                    continue;
                }
                match c {
                    '{' => depth += 1,
                    '}' => depth = depth.saturating_sub(1),
                    _ => {}
                }
                if !c.is_whitespace() {
                    last_significant =
                        if c.is_alphanumeric() || c == '_' || c == '$' || c == ')' || c == ']' {
                            'a'
                        } else {
                            c
                        };
                    // `return /x/`: a keyword before a slash starts a regex.
                    if c.is_alphabetic() {
                        let word: String = s[i..]
                            .iter()
                            .take_while(|c| c.is_alphanumeric() || **c == '_')
                            .collect();
                        let prev_ok = i == 0 || !(s[i - 1].is_alphanumeric() || s[i - 1] == '_');
                        if prev_ok && matches!(word.as_str(), "return" | "typeof" | "case") {
                            i += word.len();
                            last_significant = '(';
                            continue;
                        }
                        if prev_ok {
                            i += word.len();
                            continue;
                        }
                    }
                }
                i += 1;
            }
            Lang::Python => {
                // A string: an optional prefix (r, b, f, u and pairs), one or three quotes.
                let prefix = s[i..]
                    .iter()
                    .take_while(|c| "rRbBfFuU".contains(**c))
                    .count();
                let starts_word = i == 0 || !(s[i - 1].is_alphanumeric() || s[i - 1] == '_');
                let q = s.get(i + prefix).copied().unwrap_or('\0');
                if (prefix == 0 || (starts_word && prefix <= 2)) && (q == '"' || q == '\'') {
                    let open = i + prefix;
                    let triple = s[open..].starts_with(&[q, q, q]);
                    let quote: Vec<char> = vec![q; if triple { 3 } else { 1 }];
                    let end = quoted_end(&s, open, &quote);
                    let open_len = prefix + quote.len();
                    record(
                        &mut literals,
                        &s,
                        &mut code,
                        (i, end),
                        (open_len, quote.len()),
                        false,
                        true,
                    );
                    i = end;
                    continue;
                }
                if c.is_alphanumeric() || c == '_' {
                    while i < s.len() && (s[i].is_alphanumeric() || s[i] == '_') {
                        i += 1;
                    }
                    continue;
                }
                i += 1;
            }
        }
    }
    Lexed {
        literals,
        code: code.into_iter().collect(),
    }
}

/// The names three.js's GLTFLoader gives glTF attributes (its `ATTRIBUTES` table, else the
/// name in lower case), as engines/three/furbake.js's `threeAttributeName` gives them.
fn three_spelling(name: &str) -> String {
    match name.strip_prefix("TEXCOORD_") {
        Some("0") => "uv".into(),
        Some(n) => format!("uv{n}"),
        None => match name {
            "COLOR_0" => "color".into(),
            "JOINTS_0" => "skinIndex".into(),
            "WEIGHTS_0" => "skinWeight".into(),
            _ => name.to_lowercase(),
        },
    }
}

/// The names Blender's glTF importer gives them, as format.py's `blender_attribute` does.
fn blender_spelling(name: &str) -> String {
    match name
        .strip_prefix("TEXCOORD_")
        .and_then(|n| n.parse::<u32>().ok())
    {
        Some(0) => "UVMap".into(),
        Some(n) => format!("UVMap.{n:03}"),
        None if name == "COLOR_0" => "Color".into(),
        None => name.into(),
    }
}

/// Every name a source in `lang` must not type: the glTF names, and its engine's spellings.
fn needles(lang: Lang) -> Vec<String> {
    let gltf: Vec<&str> = Attribute::ALL
        .iter()
        .map(|a| a.name())
        .chain([v1::LAYER, v1::FUR_DIRECTION, v1::FUR_MASK, v1::SKIN_UV])
        .collect();
    let mut out: Vec<String> = gltf.iter().map(|n| n.to_string()).collect();
    out.extend(gltf.iter().map(|n| match lang {
        Lang::Rust => n.to_string(),
        Lang::Js => three_spelling(n),
        Lang::Python => blender_spelling(n),
    }));
    out.sort();
    out.dedup();
    out
}

/// The one place in each port its importer's naming rule types the base spellings: allowed
/// there exactly as often as listed, and the test fails if an allowance goes unused.
const RULES: [(&str, &str, usize); 6] = [
    ("engines/three/furbake.js", "uv", 1),
    ("engines/three/furbake.js", "color", 1),
    ("engines/three/furbake.js", "skinIndex", 1),
    ("engines/three/furbake.js", "skinWeight", 1),
    ("engines/blender/furbake_blender/format.py", "UVMap", 1),
    ("engines/blender/furbake_blender/format.py", "Color", 1),
];

/// The names typed by hand in one source: `(line, what)` for each.
fn findings(src: &str, lang: Lang) -> Vec<(usize, String)> {
    let lexed = lex(src, lang);
    let needles = needles(lang);
    let mut out = Vec::new();
    for l in &lexed.literals {
        // In Python, a key into a generated table (`ATTRIBUTES["COLOR_0"]`: a wrong one is a
        // KeyError) and a Blender node socket (`outputs["Color"]`) are no attribute names.
        let subscript = l.before.trim_end();
        let key = lang == Lang::Python
            && ["ATTRIBUTES[", "inputs[", "outputs["]
                .iter()
                .any(|k| subscript.ends_with(k));
        if !l.piece && !key && needles.contains(&l.text) {
            out.push((l.line, format!("the literal \"{}\"", l.text)));
        }
        if lang == Lang::Js {
            // GLSL in a template: `attribute vec3 _fur;`.
            for (n, line) in l.text.lines().enumerate() {
                let words: Vec<&str> = line.split_whitespace().collect();
                if let ["attribute", _, name] = words.as_slice() {
                    let name = name.trim_end_matches(';');
                    if needles.iter().any(|x| x == name) {
                        out.push((
                            l.line + n,
                            format!("the GLSL declaration `{}`", line.trim()),
                        ));
                    }
                }
            }
        }
    }
    if lang == Lang::Js {
        for (n, line) in lexed.code.lines().enumerate() {
            let mut rest = line;
            while let Some(at) = rest.find(".attributes.") {
                rest = &rest[at + ".attributes.".len()..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '$')
                    .collect();
                if needles.contains(&name) {
                    out.push((n + 1, format!("the property `.attributes.{name}`")));
                }
            }
        }
    }
    out
}

fn walk(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries {
        let path = entry.unwrap().path();
        if path.is_dir() {
            walk(&path, ext, out);
        } else if path.extension().and_then(|e| e.to_str()) == Some(ext) {
            out.push(path);
        }
    }
}

/// Every source the rule covers, with its language, relative to the repository root.
fn sources() -> Vec<(String, Lang)> {
    let root = repo_root();
    let mut rust = Vec::new();
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        walk(&entry.unwrap().path().join("src"), "rs", &mut rust);
    }
    for dir in ["src", "benches", "engines/bevy/src"] {
        walk(&root.join(dir), "rs", &mut rust);
    }
    let flat = |dir: &str, ext: &str| -> Vec<PathBuf> {
        let mut v = Vec::new();
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().and_then(|e| e.to_str()) == Some(ext) {
                v.push(p);
            }
        }
        v
    };
    let exempt = [
        "crates/furbake-core/src/format.rs",
        "crates/furbake-core/src/format/ports.rs",
        ports::JS_PATH,
        ports::PYTHON_PATH,
        furbake_technique::ports::JS_PATH,
        furbake_technique::ports::PYTHON_PATH,
    ];
    let mut out = Vec::new();
    for (paths, lang) in [
        (rust, Lang::Rust),
        (flat("engines/three", "js"), Lang::Js),
        (flat("engines/blender/furbake_blender", "py"), Lang::Python),
    ] {
        for p in paths {
            let rel = p
                .strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            if !exempt.contains(&rel.as_str()) {
                out.push((rel, lang));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn no_crate_or_port_types_an_attribute_name() {
    let sources = sources();
    for needed in [
        "crates/furbake-core/src/demo.rs",
        "crates/furbake-viewer/src/lib.rs",
        "engines/bevy/src/lib.rs",
        "engines/three/furbake.js",
        "engines/three/viewer.js",
        "engines/blender/furbake_blender/material.py",
        "benches/support/mod.rs",
    ] {
        assert!(sources.iter().any(|(p, _)| p == needed), "walks {needed}");
    }
    let mut errors = Vec::new();
    let mut used = vec![0usize; RULES.len()];
    for (path, lang) in &sources {
        let text = std::fs::read_to_string(repo_root().join(path)).unwrap();
        for (line, what) in findings(&text, *lang) {
            let rule = RULES
                .iter()
                .position(|(p, n, _)| p == path && what == format!("the literal \"{n}\""));
            match rule {
                Some(r) if used[r] < RULES[r].2 => used[r] += 1,
                _ => errors.push(format!("{path}:{line}: {what}")),
            }
        }
    }
    for (r, (path, name, count)) in RULES.iter().enumerate() {
        if used[r] != *count {
            errors.push(format!(
                "{path}: its naming rule types \"{name}\" {} times, not {count}: update RULES",
                used[r]
            ));
        }
    }
    assert!(
        errors.is_empty(),
        "attribute names typed outside furbake_core::format and the generated name modules \
         (read format::Attribute / format::v1 in Rust, format.js / format_names.py in the ports):\n{}",
        errors.join("\n")
    );
}

/// The control: the scanner catches a planted name in each language (a literal, a three.js
/// property, a GLSL declaration), and passes the same names in comments and inside longer text.
#[test]
fn the_scanner_catches_a_planted_name_and_not_a_comment() {
    let rust = r##"
// A comment about _FUR: "_FUR" is the fur direction.
/* and "TEXCOORD_1" in a block /* nested "_LAYER" */ */
fn f<'a>(x: &'a str) -> char {
    let ok = "the _FUR attribute";
    let raw = r#"{"POSITION": 0}"#;
    let quote = '"';
    let planted = "_FUR";
    quote
}
#[cfg(test)]
mod tests {
    const IN_A_TEST: &str = "TEXCOORD_1";
}
const AFTER: &str = "COLOR_1";
"##;
    let found: Vec<usize> = findings(rust, Lang::Rust).iter().map(|f| f.0).collect();
    assert_eq!(found, [8, 15], "{:?}", findings(rust, Lang::Rust));

    let js = "// geo.attributes.uv1 in a comment, and '_FUR'\n\
              const a = geo.attributes[L.FUR];\n\
              const re = /['\"]/g;\n\
              const b = `attribute vec3 ${L.FUR};\\nfoo`;\n\
              if (!geo.attributes.uv2) throw new Error(`no ${'_fur'} here`);\n\
              const glsl = `\n#ifdef X\nattribute vec2 uv1;\n#endif\n`;\n";
    let found = findings(js, Lang::Js);
    let lines: Vec<usize> = found.iter().map(|f| f.0).collect();
    assert_eq!(lines, [5, 8, 5], "{found:?}");

    let py = "# \"UVMap.001\" in a comment\n\
              \"\"\"A docstring naming _FUR.\"\"\"\n\
              copy = node(uv_map=\"UVMap.001\")\n\
              b.link(tex.outputs[\"Color\"], x)\n\
              uv = blender_attribute(names.ATTRIBUTES[\"TEXCOORD_0\"])\n\
              fur = f\"{prefix}_FUR\"\n\
              layer = named('_LAYER')\n";
    let lines: Vec<usize> = findings(py, Lang::Python).iter().map(|f| f.0).collect();
    assert_eq!(lines, [3, 7], "{:?}", findings(py, Lang::Python));
}
