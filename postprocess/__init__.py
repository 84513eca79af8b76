"""oddsweep post-processing: load results files (oddsweep_results) and draw the paper's figures."""
