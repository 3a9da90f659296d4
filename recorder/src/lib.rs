//! MCAP recording of every topic and the recorder process
