"""What the long-running modal operators (Render Ring, Reconstruct) share: a timer that drives
them, the window manager's progress bar and a status-bar line."""


def begin(context, operator, interval_s: float):
    """Adds the timer and the modal handler, and opens the progress bar; returns the timer."""
    wm = context.window_manager
    timer = wm.event_timer_add(interval_s, window=context.window)
    wm.modal_handler_add(operator)
    wm.progress_begin(0, 1)
    return timer


def update(context, fraction: float, message: str) -> None:
    context.window_manager.progress_update(fraction)
    if context.workspace is not None:
        context.workspace.status_text_set(f"lumitree: {message}")


def end(context, timer) -> None:
    """Removes the timer (if any), closes the progress bar and clears the status line."""
    wm = context.window_manager
    if timer is not None:
        wm.event_timer_remove(timer)
    wm.progress_end()
    if context.workspace is not None:
        context.workspace.status_text_set(None)
