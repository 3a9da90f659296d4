//! control laws (FF, FF+PD, flight PD) and the controller process
