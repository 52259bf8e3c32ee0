# Plots of bench/run_benchmarks.sh: particle-steps per second against N, and the near-field
# time per force evaluation, direct against tree. Called with -e "dir='...'".
set terminal pngcairo size 800,500 font "DejaVu Sans,11"
set logscale x
set grid
set key top right
set output dir."/scaling.png"
set title "Explicit step, cut-off near field (0.3 m): throughput against N"
set xlabel "particles N"
set ylabel "particle-steps per second"
set logscale y
plot dir."/scaling.dat" using 1:2 with linespoints lw 2 title "1 thread", \
     "" using 1:3 with linespoints lw 2 title "2 threads"
set output dir."/near_field_tree.png"
set title "Near field over all pairs: time per force evaluation"
set ylabel "seconds"
plot dir."/tree.dat" using ($2==0.25?$1:1/0):3 with linespoints lw 2 title "direct sum", \
     "" using ($2==0.25?$1:1/0):4 with linespoints lw 2 title "tree, theta 0.25", \
     "" using ($2==0.5?$1:1/0):4 with linespoints lw 2 title "tree, theta 0.5", \
     "" using ($2==0.7?$1:1/0):4 with linespoints lw 2 title "tree, theta 0.7"
