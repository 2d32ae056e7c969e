//! The Rust code blocks of the user pages, compiled and run by `cargo test --doc -p page-examples`
//! (rustdoc runs every ```rust block of the included Markdown). A page whose Rust example no
//! longer builds against the library fails here; python/tests/test_user_page_code.py checks that
//! every page with a Rust block is listed.

#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct Readme;

#[cfg(doctest)]
#[doc = include_str!("../../../docs/src/library/keso-control.md")]
pub struct KesoControlPage;
