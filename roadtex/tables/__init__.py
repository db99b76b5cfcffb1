"""Tables of the study (CSV + Markdown)."""
