"""Rule measurement_accuracy: the stereo accuracy table and figure (results/tables/measurement_accuracy.*)."""

from roadtex.logs import log_to
from roadtex.report.measurement_figure import plot_measurement_accuracy
from roadtex.tables.markdown import write_table
from roadtex.tables.measurement_accuracy import measurement_accuracy, read_validations

with log_to(snakemake.log[0]):
    validations = read_validations(snakemake.input)
    write_table(measurement_accuracy(validations), snakemake.output.csv, snakemake.output.md,
                title="Stereo measurement accuracy against the virtual site's known surfaces")
    plot_measurement_accuracy(validations, snakemake.output.png)
