"""Traffic between robots: which pairs meet, the paper's rules turned into decisions, their release."""
