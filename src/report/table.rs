//! One writer for the tables that are written both as Markdown and as CSV:
//! cells are formatted once, by the caller, and laid out here.

/// A table of preformatted cells.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column names.
    pub fn new(header: &[&str]) -> Table {
        Table {
            header: header.iter().map(|h| h.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row (as many cells as columns).
    pub fn row(&mut self, cells: Vec<String>) {
        debug_assert_eq!(cells.len(), self.header.len());
        self.rows.push(cells);
    }

    /// `| a | b |` lines under a `|---|---|` rule, each line ending in `\n`;
    /// an empty cell is `| |`.
    pub fn markdown(&self) -> String {
        let line = |cells: &[String]| {
            let mut l = String::from("|");
            for c in cells {
                if c.is_empty() {
                    l.push_str(" |");
                } else {
                    l.push(' ');
                    l.push_str(c);
                    l.push_str(" |");
                }
            }
            l.push('\n');
            l
        };
        let mut s = line(&self.header);
        s.push_str(&format!("|{}\n", "---|".repeat(self.header.len())));
        for r in &self.rows {
            s.push_str(&line(r));
        }
        s
    }

    /// Comma-separated lines, header first (cells must hold no comma).
    pub fn csv(&self) -> String {
        let mut s = self.header.join(",") + "\n";
        for r in &self.rows {
            s.push_str(&r.join(","));
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_and_csv_layouts() {
        let mut t = Table::new(&["code", "mean"]);
        t.row(vec!["`00001`".into(), "0.5".into()]);
        assert_eq!(
            t.markdown(),
            "| code | mean |\n|---|---|\n| `00001` | 0.5 |\n"
        );
        assert_eq!(t.csv(), "code,mean\n`00001`,0.5\n");
    }
}
