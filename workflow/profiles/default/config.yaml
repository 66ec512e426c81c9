# Local execution on this machine's cores (`make run` adds --cores).
printshellcmds: false
keep-going: false
rerun-incomplete: true
latency-wait: 5
show-failed-logs: true
