# Local execution on this machine's cores (`make run` adds --cores).
printshellcmds: false
# one failed chain does not stop the others; the failure is reported at the end
keep-going: true
# No retries here: locally a job has no time limit and no node to lose, so a failure is the
# segment's own (a deck error, a column that does not settle) and would fail again.
retries: 0
rerun-incomplete: true
latency-wait: 5
show-failed-logs: true
