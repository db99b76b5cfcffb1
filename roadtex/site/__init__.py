"""The virtual test site: physically modelled surfaces and virtual instruments.

It *generates* campaigns (raw measurement files laid out as real instruments
write them, plus ground truth under ``truth/``). Processing modules never
import this package; only the campaign-generation rule, validation and tests do.
"""
