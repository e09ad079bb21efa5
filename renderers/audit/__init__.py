"""A frame held against the truth: the census, and the curves where chambers meet.

Takes frames; gives the honest ledger, interior agreement, the flip census and arbitration by the exact
oracle (``census``), and the chamber boundaries as zero sets of the renderers' own quantities
(``boundaries``).
"""
