//! Markdown as a reader's renderer sees it (pulldown-cmark, tables on):
//! the tables it renders against the tables the text holds.

use pulldown_cmark::{Event, Options, Parser, Tag};

/// Tables the text holds: one per delimiter row (`|---|:---:|`), whatever
/// the line above it looks like.
pub fn tables_written(md: &str) -> usize {
    md.lines().filter(|l| is_delimiter_row(l)).count()
}

fn is_delimiter_row(line: &str) -> bool {
    let t = line.trim();
    t.starts_with('|') && t.contains('-') && t.chars().all(|c| matches!(c, '|' | '-' | ':' | ' '))
}

/// Tables a renderer draws, each with its header's cells (as text).
pub fn tables_rendered(md: &str) -> Vec<Vec<String>> {
    let mut tables = Vec::new();
    let (mut in_head, mut cell) = (false, None::<String>);
    for ev in Parser::new_ext(md, Options::ENABLE_TABLES) {
        match ev {
            Event::Start(Tag::Table(_)) => tables.push(Vec::new()),
            Event::Start(Tag::TableHead) => in_head = true,
            Event::End(pulldown_cmark::TagEnd::TableHead) => in_head = false,
            Event::Start(Tag::TableCell) if in_head => cell = Some(String::new()),
            Event::End(pulldown_cmark::TagEnd::TableCell) => {
                if let (Some(c), Some(t)) = (cell.take(), tables.last_mut()) {
                    t.push(c);
                }
            }
            Event::Text(t) | Event::Code(t) => {
                if let Some(c) = cell.as_mut() {
                    c.push_str(&t);
                }
            }
            _ => {}
        }
    }
    tables
}

/// Lists a renderer draws.
pub fn lists_rendered(md: &str) -> usize {
    Parser::new_ext(md, Options::ENABLE_TABLES)
        .filter(|e| matches!(e, Event::Start(Tag::List(_))))
        .count()
}

/// Asserts that every table `md` holds renders as one.
pub fn assert_every_table_renders(md: &str, what: &str) {
    let written = tables_written(md);
    let rendered = tables_rendered(md);
    assert_eq!(
        rendered.len(),
        written,
        "{what}: {written} table(s) written, {} rendered (a table must start a line of its own after a blank line)",
        rendered.len()
    );
}
