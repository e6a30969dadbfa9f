"""The learning stages: stage 1 (extract, real import), stage 2 (refine, contact adjustment)."""
