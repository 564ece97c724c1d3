"""The shift report (issue 13): deliveries, on-time %, delivery times, problems and utilisation from a task database."""
