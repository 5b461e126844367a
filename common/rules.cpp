// Implementation in progress (track helper).
