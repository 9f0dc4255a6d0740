"""Motion importers: each converts its format to our conventions at the edge."""
