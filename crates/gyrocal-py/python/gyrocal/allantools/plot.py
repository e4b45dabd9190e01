"""allantools 2024.6's ``Plot``: a log-log matplotlib figure of ``Dataset`` results."""


class Plot(object):
    """A log-log figure; ``plot(dataset)`` adds a curve."""

    def __init__(self, no_display=False):
        try:
            import matplotlib
            if no_display:
                matplotlib.use('Agg')
            import matplotlib.pyplot as plt
            self.plt = plt
        except ImportError:
            raise RuntimeError("Matplotlib is required for plotting")
        self.fig, self.ax = plt.subplots()
        self.ax.set_xscale("log")
        self.ax.set_yscale("log")

    def plot(self, atDataset, errorbars=False, grid=False, **kwargs):
        if errorbars:
            self.ax.errorbar(atDataset.out["taus"], atDataset.out["stat"],
                             yerr=atDataset.out["stat_err"], **kwargs)
        else:
            self.ax.plot(atDataset.out["taus"], atDataset.out["stat"], **kwargs)
        self.ax.set_xlabel("Tau")
        self.ax.set_ylabel(atDataset.out["stat_id"])
        if grid:
            self.ax.grid(True, which="minor", ls="-", color='0.65')
            self.ax.grid(True, which="major", ls="-", color='0.25')
        else:
            self.ax.grid(False)

    def show(self):
        self.plt.show()

    def save(self, f):
        self.plt.savefig(f)
