//! The docs book (`docs/`, built with mdBook): each FMU's standalone documentation page, and
//! the link check of the README and the book.
//!
//! - [`fmu_documentation`] renders `docs/src/fmus/<Name>.md` (its `{{#include ...}}`
//!   directives resolved like mdBook's) into the standalone HTML page that goes into the FMU as
//!   `documentation/index.html`. The archive carries that one page and not the book, so links
//!   into the rest of the book (or the repository) become their plain text; links to a heading
//!   of the same page (`#...`) and absolute links (`https:`, `mailto:`, ...) are kept.
//! - [`check_links`] checks every relative link and image of `README.md` and of every page
//!   under `docs/src/` (includes resolved): the target file exists, a `#fragment` names a
//!   heading of the target page (mdBook's heading-id rule, [`heading_id`]), a book page links
//!   only to files inside `docs/src/` and to pages listed in `SUMMARY.md` (the built book holds
//!   nothing else), and every include names a readable file. All broken links are reported.
//!
//! Heading ids follow mdBook 0.4 (`utils::unique_id_from_content`): the heading's text
//! (inline code included, tags dropped), lowercased, whitespace to `-`, every character other
//! than alphanumerics, `-` and `_` dropped; a repeated id in one page gets `-1`, `-2`, ...; an
//! explicit `{#id}` attribute wins.

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use pulldown_cmark::{CowStr, Event, Options, Parser, Tag, TagEnd};

/// The book's sources, relative to the repository root.
const BOOK_SRC: &str = "docs/src";
/// mdBook's limit on nested includes.
const MAX_INCLUDE_DEPTH: usize = 10;

/// The standalone HTML page of FMU `name` (KesoAsmc, EhaPlant, TrapezoidReference): the book
/// page `docs/src/fmus/<name>.md` with its includes resolved, links into the rest of the book
/// turned into plain text, a title (the page's first heading) and a small inline style sheet.
pub fn fmu_documentation(root: &Path, name: &str) -> Result<String, String> {
    let root = &absolute(root)?;
    let page = root.join(BOOK_SRC).join("fmus").join(format!("{name}.md"));
    let source = read(&page)?;
    let mut missing = Vec::new();
    let text = resolve_includes(&source, parent(&page), 0, &mut missing);
    if let Some((include, why)) = missing.first() {
        return Err(format!("{}: {include}: {why}", page.display()));
    }

    let events: Vec<Event> = Parser::new_ext(&text, options()).collect();
    let ids = heading_ids(&events);
    let mut title = None;
    let mut out = Vec::with_capacity(events.len());
    let mut heading = 0;
    let mut in_h1 = false;
    // For each open link: whether its tags are kept.
    let mut links: Vec<bool> = Vec::new();
    for event in events {
        match event {
            Event::Start(Tag::Heading {
                level,
                id: _,
                classes,
                attrs,
            }) => {
                let id = ids[heading].clone();
                heading += 1;
                in_h1 = title.is_none() && level == pulldown_cmark::HeadingLevel::H1;
                if in_h1 {
                    title = Some(String::new());
                }
                out.push(Event::Start(Tag::Heading {
                    level,
                    id: Some(CowStr::from(id)),
                    classes,
                    attrs,
                }));
            }
            Event::End(TagEnd::Heading(level)) => {
                in_h1 = false;
                out.push(Event::End(TagEnd::Heading(level)));
            }
            Event::Text(ref t) | Event::Code(ref t) if in_h1 => {
                title.get_or_insert_with(String::new).push_str(t);
                out.push(event);
            }
            Event::Start(Tag::Link {
                link_type,
                dest_url,
                title: link_title,
                id,
            }) => {
                let keep = dest_url.starts_with('#') || is_absolute(&dest_url);
                links.push(keep);
                if keep {
                    out.push(Event::Start(Tag::Link {
                        link_type,
                        dest_url,
                        title: link_title,
                        id,
                    }));
                }
            }
            Event::End(TagEnd::Link) => {
                if links.pop().unwrap_or(true) {
                    out.push(Event::End(TagEnd::Link));
                }
            }
            Event::Start(Tag::Image { ref dest_url, .. }) if !is_absolute(dest_url) => {
                return Err(format!(
                    "{}: image `{dest_url}`: the FMU's documentation/index.html is one page \
                     and cannot carry images",
                    page.display()
                ));
            }
            other => out.push(other),
        }
    }

    let mut body = String::new();
    pulldown_cmark::html::push_html(&mut body, out.into_iter());
    let title = title.unwrap_or_else(|| name.to_owned());
    let mut html = String::new();
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    html.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    let _ = writeln!(html, "<title>{}</title>", escape_html(title.trim()));
    html.push_str(STYLE);
    html.push_str("</head>\n<body>\n");
    let _ = writeln!(
        html,
        "<!-- generated from docs/src/fmus/{name}.md: cargo run -p xtask -- generate -->"
    );
    html.push_str(&body);
    html.push_str("</body>\n</html>\n");
    Ok(html)
}

const STYLE: &str = "<style>
body { font-family: system-ui, -apple-system, \"Segoe UI\", Roboto, sans-serif; line-height: 1.5;
       max-width: 60rem; margin: 2rem auto; padding: 0 1rem; color: #222; }
h1, h2, h3 { line-height: 1.2; }
code, pre { font-family: ui-monospace, Consolas, \"DejaVu Sans Mono\", monospace; font-size: 0.9em; }
pre { background: #f5f5f5; padding: 0.75rem; overflow-x: auto; }
table { border-collapse: collapse; font-size: 0.9em; margin: 1rem 0; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
</style>
";

/// Every relative link and image of `README.md` and of every page under `docs/src/` that does
/// not resolve (see the module documentation); `Err` lists them all, one a line.
pub fn check_links(root: &Path) -> Result<(), String> {
    let root = &absolute(root)?;
    let book = root.join(BOOK_SRC);
    let mut files = vec![root.join("README.md")];
    if book.is_dir() {
        markdown_files(&book, &mut files).map_err(|e| format!("{}: {e}", book.display()))?;
    } else {
        return Err(format!("{}: no such directory", book.display()));
    }
    let summary = book.join("SUMMARY.md");
    let listed = summary_pages(&summary)?;

    let mut pages = Pages::default();
    let mut broken = Vec::new();
    for file in &files {
        let in_book = file.starts_with(&book);
        let text = match pages.text(file, in_book) {
            Ok(t) => t,
            Err(e) => {
                broken.push(e);
                continue;
            }
        };
        let shown = display(root, file);
        for (include, why) in &text.missing {
            broken.push(format!("{shown}: {include}: {why}"));
        }
        for link in links_of(&text.text) {
            if let Err(why) = check_link(root, &book, &listed, file, in_book, &link, &mut pages) {
                broken.push(format!("{shown}: link `{link}`: {why}"));
            }
        }
    }
    if broken.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} broken link{}:\n{}",
            broken.len(),
            if broken.len() == 1 { "" } else { "s" },
            broken.join("\n")
        ))
    }
}

fn check_link(
    root: &Path,
    book: &Path,
    listed: &BTreeSet<PathBuf>,
    file: &Path,
    in_book: bool,
    link: &str,
    pages: &mut Pages,
) -> Result<(), String> {
    let (path, fragment) = match link.split_once('#') {
        Some((p, f)) => (p, Some(f)),
        None => (link, None),
    };
    let path = percent_decode(path.split_once('?').map_or(path, |(p, _)| p));
    let target = if path.is_empty() {
        file.to_path_buf()
    } else if let Some(rooted) = path.strip_prefix('/') {
        // Site-absolute: the book's root in the book, the repository's in the README.
        if in_book { book } else { root }.join(rooted)
    } else {
        parent(file).join(&path)
    };
    let mut target = normalize(&target);
    if in_book {
        if !target.starts_with(book) {
            return Err(format!(
                "points outside {BOOK_SRC}/ ({}): the built book does not contain it",
                display(root, &target)
            ));
        }
        // mdBook renders page.md as page.html; a link may name either.
        if target.extension().is_some_and(|e| e == "html") {
            target.set_extension("md");
        }
    }
    if !target.exists() {
        return Err(format!("{} does not exist", display(root, &target)));
    }
    let is_page = target.extension().is_some_and(|e| e == "md");
    if in_book && is_page && !path.is_empty() && !listed.contains(&target) {
        return Err(format!(
            "{} is not listed in {BOOK_SRC}/SUMMARY.md, so the book does not render it",
            display(root, &target)
        ));
    }
    match fragment {
        Some(fragment) if is_page && !fragment.is_empty() => {
            let fragment = percent_decode(fragment);
            let ids = pages.ids(&target, target.starts_with(book))?;
            if ids.contains(&fragment) {
                Ok(())
            } else {
                Err(format!(
                    "no heading with id `{fragment}` in {}",
                    display(root, &target)
                ))
            }
        }
        // Fragments of other files (source lines, HTML) are not checked.
        _ => Ok(()),
    }
}

/// The pages read so far, with includes resolved (book pages only) and their heading ids.
#[derive(Default)]
struct Pages {
    texts: HashMap<PathBuf, Resolved>,
    ids: HashMap<PathBuf, BTreeSet<String>>,
}

struct Resolved {
    text: String,
    /// (the include directive, why it failed)
    missing: Vec<(String, String)>,
}

impl Pages {
    fn text(&mut self, file: &Path, resolve: bool) -> Result<&Resolved, String> {
        if !self.texts.contains_key(file) {
            let source = read(file)?;
            let mut missing = Vec::new();
            let text = if resolve {
                resolve_includes(&source, parent(file), 0, &mut missing)
            } else {
                source
            };
            self.texts
                .insert(file.to_path_buf(), Resolved { text, missing });
        }
        Ok(&self.texts[file])
    }

    fn ids(&mut self, file: &Path, resolve: bool) -> Result<&BTreeSet<String>, String> {
        if !self.ids.contains_key(file) {
            let text = &self.text(file, resolve)?.text;
            let events: Vec<Event> = Parser::new_ext(text, options()).collect();
            let ids = heading_ids(&events).into_iter().collect();
            self.ids.insert(file.to_path_buf(), ids);
        }
        Ok(&self.ids[file])
    }
}

/// mdBook's id of one heading text: lowercase (ASCII), whitespace to `-`, everything but
/// alphanumerics, `-` and `_` dropped.
pub fn heading_id(text: &str) -> String {
    text.trim()
        .trim_start_matches('#')
        .trim()
        .chars()
        .filter_map(|c| {
            if c.is_alphanumeric() || c == '_' || c == '-' {
                Some(c.to_ascii_lowercase())
            } else if c.is_whitespace() {
                Some('-')
            } else {
                None
            }
        })
        .collect()
}

/// The id of every heading in `events`, in order, made unique the way mdBook does.
fn heading_ids(events: &[Event]) -> Vec<String> {
    let mut counter: HashMap<String, usize> = HashMap::new();
    let mut ids = Vec::new();
    let mut current: Option<(Option<String>, String)> = None;
    for event in events {
        match event {
            Event::Start(Tag::Heading { id, .. }) => {
                current = Some((id.as_ref().map(|i| i.to_string()), String::new()));
            }
            Event::End(TagEnd::Heading(_)) => {
                if let Some((explicit, text)) = current.take() {
                    ids.push(match explicit {
                        Some(id) => id,
                        None => {
                            let id = heading_id(&text);
                            let n = counter.entry(id.clone()).or_insert(0);
                            let unique = if *n == 0 { id } else { format!("{id}-{n}") };
                            *n += 1;
                            unique
                        }
                    });
                }
            }
            Event::Text(t) | Event::Code(t) => {
                if let Some((_, text)) = current.as_mut() {
                    text.push_str(t);
                }
            }
            Event::SoftBreak | Event::HardBreak => {
                if let Some((_, text)) = current.as_mut() {
                    text.push(' ');
                }
            }
            _ => {}
        }
    }
    ids
}

/// The destinations of every link and image in `text`, including `href`/`src` attributes of
/// raw HTML, minus absolute URLs.
fn links_of(text: &str) -> Vec<String> {
    let mut links = Vec::new();
    for event in Parser::new_ext(text, options()) {
        match event {
            Event::Start(Tag::Link { dest_url, .. })
            | Event::Start(Tag::Image { dest_url, .. }) => links.push(dest_url.to_string()),
            Event::Html(html) | Event::InlineHtml(html) => {
                if html.trim_start().starts_with("<!--") {
                    continue;
                }
                for attr in ["href=\"", "src=\""] {
                    let mut rest = &html[..];
                    while let Some(at) = rest.find(attr) {
                        rest = &rest[at + attr.len()..];
                        if let Some(end) = rest.find('"') {
                            links.push(rest[..end].to_owned());
                            rest = &rest[end..];
                        }
                    }
                }
            }
            _ => {}
        }
    }
    links.retain(|l| !l.is_empty() && !is_absolute(l));
    links
}

/// The pages `SUMMARY.md` links to.
fn summary_pages(summary: &Path) -> Result<BTreeSet<PathBuf>, String> {
    let text = read(summary)?;
    Ok(links_of(&text)
        .into_iter()
        .filter(|l| !l.starts_with('#'))
        .map(|l| normalize(&parent(summary).join(percent_decode(&l))))
        .chain(std::iter::once(summary.to_path_buf()))
        .collect())
}

/// `{{#include path}}` (also `path:N`, `path:N:M`, `path::M`, `path:N:`, `path:anchor`)
/// replaced by the file's text, relative to `dir`, recursively as mdBook does; `\{{#...}}`
/// loses its backslash. A file that cannot be read leaves the directive in place and is
/// recorded in `missing`.
fn resolve_includes(
    text: &str,
    dir: &Path,
    depth: usize,
    missing: &mut Vec<(String, String)>,
) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("{{") {
        let escaped = rest[..at].ends_with('\\');
        let Some(len) = rest[at..].find("}}") else {
            break;
        };
        let directive = &rest[at..at + len + 2];
        let inner = directive[2..directive.len() - 2].trim_start();
        let include = inner
            .strip_prefix("#include")
            .filter(|a| a.starts_with(char::is_whitespace));
        match include {
            Some(_) if escaped => {
                out.push_str(&rest[..at - 1]);
                out.push_str(directive);
            }
            Some(args) => {
                out.push_str(&rest[..at]);
                let arg = args.split_whitespace().next().unwrap_or("");
                let (file, range) = match arg.split_once(':') {
                    Some((f, r)) => (f, Some(r)),
                    None => (arg, None),
                };
                let target = dir.join(file);
                match std::fs::read_to_string(&target)
                    .map_err(|e| format!("cannot read {}: {e}", normalize(&target).display()))
                    .and_then(|content| select(&content, range))
                {
                    Ok(part) => {
                        if depth < MAX_INCLUDE_DEPTH {
                            out.push_str(&resolve_includes(
                                &part,
                                parent(&target),
                                depth + 1,
                                missing,
                            ));
                        } else {
                            missing.push((directive.to_owned(), "includes nested too deep".into()));
                            out.push_str(&part);
                        }
                    }
                    Err(why) => {
                        missing.push((directive.to_owned(), why));
                        out.push_str(directive);
                    }
                }
            }
            None => out.push_str(&rest[..at + len + 2]),
        }
        rest = &rest[at + len + 2..];
    }
    out.push_str(rest);
    out
}

/// mdBook's line range or anchor selection of an included file. An anchor the file does not
/// have is an error here (mdBook would include nothing, silently).
fn select(content: &str, range: Option<&str>) -> Result<String, String> {
    let lines: Vec<&str> = content.lines().collect();
    let mut parts = range.unwrap_or("").splitn(3, ':');
    let first = parts.next();
    let start = match first {
        Some(s) if s.parse::<usize>().is_ok() => {
            Some(s.parse::<usize>().unwrap().saturating_sub(1))
        }
        Some("") | None => None,
        Some(anchor) => return anchored(&lines, anchor),
    };
    let end = parts.next().map(|s| s.parse::<usize>());
    let (from, to) = match (start, end) {
        (Some(s), Some(Ok(e))) => (s, e),
        (Some(s), Some(Err(_))) => (s, usize::MAX),
        (Some(s), None) => (s, s + 1),
        (None, Some(Ok(e))) => (0, e),
        (None, _) => (0, usize::MAX),
    };
    Ok(lines
        .iter()
        .skip(from)
        .take(to.saturating_sub(from))
        .copied()
        .collect::<Vec<_>>()
        .join("\n"))
}

/// The lines between `ANCHOR: name` and `ANCHOR_END: name` (or the end), without any anchor
/// lines; an error when no `ANCHOR: name` line exists.
fn anchored(lines: &[&str], name: &str) -> Result<String, String> {
    let marker = |line: &str, tag: &str| {
        line.find(tag).map(|at| {
            line[at + tag.len()..]
                .trim_start()
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '-')
                .collect::<String>()
        })
    };
    let mut out = Vec::new();
    let mut inside = false;
    let mut found = false;
    for line in lines {
        if inside {
            if marker(line, "ANCHOR_END:").is_some_and(|n| n == name) {
                inside = false;
            } else if marker(line, "ANCHOR:").is_none() && marker(line, "ANCHOR_END:").is_none() {
                out.push(*line);
            }
        } else if marker(line, "ANCHOR:").is_some_and(|n| n == name) {
            inside = true;
            found = true;
        }
    }
    if found {
        Ok(out.join("\n"))
    } else {
        Err(format!("no `ANCHOR: {name}` line in the included file"))
    }
}

/// mdBook's Markdown options.
fn options() -> Options {
    Options::ENABLE_TABLES
        | Options::ENABLE_FOOTNOTES
        | Options::ENABLE_STRIKETHROUGH
        | Options::ENABLE_TASKLISTS
        | Options::ENABLE_HEADING_ATTRIBUTES
}

/// `https:`, `mailto:`, `//host/...`: not a file of this repository.
fn is_absolute(link: &str) -> bool {
    if link.starts_with("//") {
        return true;
    }
    match link.split_once(':') {
        Some((scheme, _)) => {
            !scheme.is_empty()
                && scheme.starts_with(|c: char| c.is_ascii_alphabetic())
                && scheme
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
        }
        None => false,
    }
}

fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let Some(b) = std::str::from_utf8(&bytes[i + 1..i + 3])
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok())
            {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// `a/b/../c` to `a/c`, lexically.
fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for component in path.components() {
        match component {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            c => out.push(c),
        }
    }
    out
}

fn parent(path: &Path) -> &Path {
    path.parent().unwrap_or(Path::new("."))
}

fn display(root: &Path, path: &Path) -> String {
    let path = normalize(path);
    path.strip_prefix(root)
        .unwrap_or(&path)
        .display()
        .to_string()
}

/// `root` as an absolute path without `.` and `..`, so that every path derived from it compares.
fn absolute(root: &Path) -> Result<PathBuf, String> {
    std::path::absolute(root)
        .map(|p| normalize(&p))
        .map_err(|e| format!("{}: {e}", root.display()))
}

fn read(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn markdown_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    entries.sort();
    for path in entries {
        if path.is_dir() {
            markdown_files(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "md") {
            out.push(path);
        }
    }
    Ok(())
}

fn escape_html(s: &str) -> String {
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A scratch repository under the system's temp dir, removed on drop.
    pub(crate) struct Tree(pub(crate) PathBuf);

    impl Tree {
        pub(crate) fn new(name: &str, files: &[(&str, &str)]) -> Self {
            let dir =
                std::env::temp_dir().join(format!("xtask-docs-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            for (path, text) in files {
                let path = dir.join(path);
                std::fs::create_dir_all(path.parent().unwrap()).unwrap();
                std::fs::write(path, text).unwrap();
            }
            Tree(dir)
        }
    }

    impl Drop for Tree {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn ids(markdown: &str) -> Vec<String> {
        heading_ids(&Parser::new_ext(markdown, options()).collect::<Vec<_>>())
    }

    #[test]
    fn heading_ids_follow_mdbooks_rule() {
        assert_eq!(
            heading_id("Time: a sampled-data controller"),
            "time-a-sampled-data-controller"
        );
        assert_eq!(
            heading_id("Platforms: Linux, Windows, aarch64 Linux"),
            "platforms-linux-windows-aarch64-linux"
        );
        assert_eq!(heading_id("FMI 2.0 FMUs"), "fmi-20-fmus");
        assert_eq!(
            heading_id("k_s and k_s0 (eqs. 19-20)"),
            "k_s-and-k_s0-eqs-19-20"
        );
        assert_eq!(
            heading_id("Bad input: what's guaranteed?"),
            "bad-input-whats-guaranteed"
        );
        assert_eq!(heading_id("A  B"), "a--b");
        // Inline code keeps its text, emphasis its words, tags are dropped.
        assert_eq!(
            ids("# The `fmi3DoStep` call of *KesoAsmc.fmu*\n"),
            ["the-fmi3dostep-call-of-kesoasmcfmu"]
        );
        assert_eq!(ids("## `<Name>.fmu` <b>bold</b>\n"), ["namefmu-bold"]);
        // Repeats are numbered; an explicit id wins and does not count.
        assert_eq!(
            ids("# Notes\n\n## Notes\n\n## Other {#custom}\n\n### Notes\n"),
            ["notes", "notes-1", "custom", "notes-2"]
        );
    }

    #[test]
    fn broken_links_and_anchors_are_all_found() {
        let tree = Tree::new(
            "broken",
            &[
                ("README.md", "[ok](docs/src/a.md#second-part) [gone](docs/src/missing.md) [bad anchor](docs/src/a.md#nope) [web](https://example.org/x)\n"),
                ("docs/src/SUMMARY.md", "# Summary\n\n- [A](a.md)\n- [B](b/b.md)\n"),
                ("docs/src/a.md", "# A\n\n## Second part\n\n[b](b/b.md#b-top) [html](b/b.html) [self](#a) [self bad](#zzz)\n\n![img](images/none.png)\n"),
                ("docs/src/b/b.md", "# B top\n\n[up](../a.md#second-part) [out](../../../README.md) [unlisted](c.md)\n\n{{#include ../../../gen/T.md}}\n\n[from include](#included-target)\n"),
                ("docs/src/b/c.md", "# C\n"),
            ],
        );
        let err = check_links(&tree.0).unwrap_err();
        let lines: Vec<&str> = err.lines().skip(1).collect();
        let expect = [
            "README.md: link `docs/src/missing.md`: docs/src/missing.md does not exist",
            "README.md: link `docs/src/a.md#nope`: no heading with id `nope` in docs/src/a.md",
            "docs/src/a.md: link `#zzz`: no heading with id `zzz` in docs/src/a.md",
            "docs/src/a.md: link `images/none.png`: docs/src/images/none.png does not exist",
            "docs/src/b/b.md: {{#include ../../../gen/T.md}}: cannot read",
            "docs/src/b/b.md: link `../../../README.md`: points outside docs/src/",
            "docs/src/b/b.md: link `c.md`: docs/src/b/c.md is not listed in docs/src/SUMMARY.md",
            "docs/src/b/b.md: link `#included-target`: no heading with id `included-target`",
        ];
        for e in expect {
            assert!(
                lines.iter().any(|l| l.starts_with(e)),
                "missing `{e}` in:\n{err}"
            );
        }
        assert_eq!(lines.len(), expect.len(), "{err}");
        assert!(err.starts_with("8 broken links:"), "{err}");

        // The include, once it exists, brings its heading; the rest then resolves.
        std::fs::create_dir_all(tree.0.join("gen")).unwrap();
        std::fs::write(tree.0.join("gen/T.md"), "## Included target\n").unwrap();
        let err = check_links(&tree.0).unwrap_err();
        assert!(err.starts_with("6 broken links:"), "{err}");
        assert!(!err.contains("included-target"), "{err}");
    }

    #[test]
    fn a_tree_without_broken_links_passes() {
        let tree = Tree::new(
            "clean",
            &[
                (
                    "README.md",
                    "See [the FMU](docs/src/fmus/X.md#variables) and [scripts](scripts/).\n",
                ),
                ("scripts/run.sh", ""),
                (
                    "docs/src/SUMMARY.md",
                    "[Intro](index.md)\n\n- [X](fmus/X.md)\n",
                ),
                (
                    "docs/src/index.md",
                    "# Intro\n\n[X](fmus/X.md) [X again](./fmus/X.html#x)\n",
                ),
                (
                    "docs/src/fmus/X.md",
                    "# X\n\n## Variables\n\n[intro](../index.md#intro)\n",
                ),
            ],
        );
        assert_eq!(check_links(&tree.0), Ok(()));
    }

    #[test]
    fn includes_take_mdbooks_ranges_and_anchors() {
        let text = "one\ntwo\n// ANCHOR: mid\nthree\nfour\n// ANCHOR_END: mid\nfive";
        let sel = |range| select(text, range).unwrap();
        assert_eq!(sel(None), text);
        assert_eq!(sel(Some("2")), "two");
        assert_eq!(sel(Some("2:4")), "two\n// ANCHOR: mid\nthree");
        assert_eq!(sel(Some("6:")), "// ANCHOR_END: mid\nfive");
        assert_eq!(sel(Some(":2")), "one\ntwo");
        assert_eq!(sel(Some("mid")), "three\nfour");
        assert!(select(text, Some("nothere")).is_err());
        let mut missing = Vec::new();
        let out = resolve_includes(
            "a \\{{#include x.md}} b",
            Path::new("/nonexistent"),
            0,
            &mut missing,
        );
        assert_eq!(out, "a {{#include x.md}} b");
        assert!(missing.is_empty());
    }

    #[test]
    fn the_fmu_page_is_standalone_html_with_includes_and_without_book_links() {
        let tree = Tree::new(
            "fmu",
            &[
                ("docs/src/SUMMARY.md", "- [X](fmus/X.md)\n"),
                ("docs/src/fmus/X.md", "# X.fmu & co\n\nSee [coupling](../coupling.md#order), [below](#variables) and [FMI](https://fmi-standard.org/).\n\n## Variables\n\n{{#include ../../../fmus/X/README.md:variables}}\n"),
                ("fmus/X/README.md", "# X\n\nSee [the guide](../../docs/src/fmus/X.md).\n\n## Variables\n\n<!-- ANCHOR: variables -->\n<!-- BEGIN X variables -->\n| name | vr |\n|---|---|\n| `u` | 1 |\n<!-- END X variables -->\n<!-- ANCHOR_END: variables -->\n"),
            ],
        );
        let html = fmu_documentation(&tree.0, "X").unwrap();
        assert!(html.starts_with("<!DOCTYPE html>"), "{html}");
        assert!(html.contains("<title>X.fmu &amp; co</title>"), "{html}");
        assert!(html.contains("<style>"), "{html}");
        assert!(
            html.contains("See coupling, <a href=\"#variables\">below</a>"),
            "{html}"
        );
        assert!(
            html.contains("<a href=\"https://fmi-standard.org/\">FMI</a>"),
            "{html}"
        );
        assert!(
            html.contains("<h2 id=\"variables\">Variables</h2>"),
            "{html}"
        );
        assert!(html.contains("<td><code>u</code></td>"), "{html}");
        assert!(!html.contains("{{#include"), "{html}");
        // Only the anchored part of the generated README: not its title, link or anchors.
        assert!(
            !html.contains("the guide") && !html.contains("ANCHOR"),
            "{html}"
        );
        assert!(html.ends_with("</html>\n"));

        std::fs::remove_file(tree.0.join("fmus/X/README.md")).unwrap();
        let err = fmu_documentation(&tree.0, "X").unwrap_err();
        assert!(
            err.contains("{{#include ../../../fmus/X/README.md:variables}}: cannot read"),
            "{err}"
        );
    }
}
