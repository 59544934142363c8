"""The locomotion system of Kokkevis, Metaxas and Badler (1995): the boxes of the paper's
Figure 2 as blocks, one file per registered prefix (``gait.GaitController`` lives in
``gait.py``), the creature model they share, and the gait figures of a run."""
