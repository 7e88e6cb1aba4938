"""The contracts between hinav's layers: the records one layer hands the next (reference,
plan, tracker output, stack context, statuses) and the registries of swappable components.

Everything above :mod:`hinav.core` may import this package; it imports nothing above core.
"""
