
"LOCAL*w.csv