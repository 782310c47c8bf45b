"""`ronde view`: a live web page of a run or a replay (state.py folds the traffic into what
the page draws, node.py serves it, page.html draws it)."""
