# Time-step size against time from steps.csv, like the paper's Fig. 13 (MODEL.md §9), with
# the sweeps and restarts of each step below. Steps that end on an output time (column 10,
# "landing") are shortened on purpose (§12.10) and left out of the dt curve.
# Variables: infile, outfile, label, dtmax.
set terminal pngcairo size 900,800 font "sans,12"
set output outfile
set datafile separator ","
set multiplot layout 2,1 title sprintf("%s: time-step adaptation", label)
set logscale y
set yrange [1e-6:1e-3]
set format y "%.0e"
set ylabel "dt [s]"
set grid
set key bottom right
plot dtmax with lines dt 2 lw 2 lc rgb "#d62020" title "dt_{max}", \
     infile every ::1 using 2:($10 == 0 ? $3 : NaN) with lines lw 1.5 lc rgb "#1f4fd8" title "accepted dt"
unset logscale y
set yrange [0:*]
set format y "%g"
set xlabel "t [s]"
set ylabel "per step"
set key top left
plot infile every ::1 using 2:4 with points pt 7 ps 0.3 lc rgb "#1f4fd8" title "sweeps K", \
     infile every ::1 using 2:6 with points pt 7 ps 0.3 lc rgb "#d62020" title "restarts"
unset multiplot
