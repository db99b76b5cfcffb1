"""Virtual instruments that sample the site and write raw files as real ones do."""
