# One frame as a side view (called by scripts/render_frames.sh): x, the fall direction, is
# vertical, y horizontal; each particle is a disc of its true radius, binder blue,
# functionalizing red (the paper's colours, MODEL.md §10). The input is the frame CSV less
# its header, sorted by z so nearer particles are drawn last.
# Variables: infile, outfile, tval (s), label.
set terminal pngcairo size 800,1000 font "sans,12"
set output outfile
set datafile separator ","
set size ratio -1
set xrange [-4.5:4.5]
set yrange [-2.6:8.0]
set xlabel "y [m]"
set ylabel "x [m]"
set title sprintf("%s\nt = %.4f s", label, tval)
set key off
set grid lc rgb "#dddddd"
# The substrate (x = -2) and the plane below which E acts (x = 2).
set object 1 rect from graph 0, first -2.6 to graph 1, first -2 fc rgb "#bbbbbb" fs solid 1.0 noborder behind
set arrow 1 from graph 0, first -2 to graph 1, first -2 nohead lw 3 lc rgb "black" front
set arrow 2 from graph 0, first 2 to graph 1, first 2 nohead lw 1 dt 2 lc rgb "#888888"
set label 1 "substrate x = -2" at graph 0.02, first -2.3 front
set label 2 "E acts below x = 2" at graph 0.02, first 2.15 tc rgb "#666666"
color(s) = s == 0 ? 0x1f4fd8 : 0xd62020
plot infile using 4:3:9:(color($2)) with circles fs solid 0.85 border rgb "#202020" lw 0.3 lc rgb variable
