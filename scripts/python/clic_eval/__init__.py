"""Trajectory evaluation tools of clic: ``evaluate`` (APE of one estimate) and ``benchmark``.

Modules:
    tum        -- reading TUM trajectory files with line-numbered errors
    evaluate   -- association, alignment, APE metrics, summary, plot; ``scripts/evaluate``
    benchmark  -- runs the estimator on (bag, config) pairs and tabulates; ``scripts/benchmark``
"""
